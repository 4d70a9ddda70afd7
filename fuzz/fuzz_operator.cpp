// Operator calibrations (operator.json): accepted only when op::validate accepts them.
#include <stdexcept>

#include "fuzz_common.hpp"
#include "io/json_input.hpp"
#include "io/operator_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const nlohmann::json j =
      ulna::io::parse_json(ulna::fuzz::text(data, size), {ulna::io::kMaxJsonFileBytes, ulna::io::kMaxJsonFileDepth}, why);
  if (j.is_discarded()) return 0;
  try {
    const ulna::op::OperatorModel m = ulna::io::operator_from_json(j);
    if (ulna::op::validate(m) != nullptr) __builtin_trap();
  } catch (const std::runtime_error&) {
  }
  return 0;
}
