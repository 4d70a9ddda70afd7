// Glove configurations (a JSON document) and raw glove samples (JSON Lines) mapped with the
// configuration read, as `ulna glove map` does.
#include <sstream>
#include <stdexcept>

#include "fuzz_common.hpp"
#include "io/glove_json.hpp"
#include "io/json_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = ulna::fuzz::text(data, size);
  // the first line is the configuration, the rest are samples
  const std::size_t nl = text.find('\n');
  std::string why;
  const nlohmann::json cj =
      ulna::io::parse_json(text.substr(0, nl), {ulna::io::kMaxJsonFileBytes, ulna::io::kMaxJsonFileDepth}, why);
  ulna::io::GloveConfig c;
  try {
    if (cj.is_discarded()) {
      c.layout = ulna::hand::builtin_layout("cyberglove-22");  // the robot map: ulna's hand (the default)
    } else {
      c = ulna::io::glove_config_from_json(cj);
    }
  } catch (const nlohmann::json::exception&) {  // read_glove_config turns these into runtime_error
    return 0;
  } catch (const std::exception&) {
    return 0;
  }
  if (c.layout.sensors.empty() || c.layout.sensors.size() > ulna::io::kMaxGloveSensors) return 0;
  try {
    const ulna::hand::GloveMapper mapper(c.layout, c.robot);
    std::istringstream in(nl == std::string::npos ? std::string() : text.substr(nl + 1));
    ulna::io::JsonLinesReader lines(in);
    nlohmann::json j;
    std::vector<double> raw;
    while (lines.next(j, why)) {
      if (!j.is_discarded() && ulna::io::parse_glove_raw(j, c.layout.sensors.size(), raw).empty()) (void)mapper.map(0.0, raw);
    }
  } catch (const std::invalid_argument&) {  // a mapper refusing a layout/robot-hand mismatch
  }
  return 0;
}
