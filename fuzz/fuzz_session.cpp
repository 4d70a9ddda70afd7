// Session files (JSON Lines of tracker, glove, raw-glove and torso samples): read_session
// must return samples and per-line errors, or throw std::runtime_error; nothing else.
#include <sstream>
#include <stdexcept>

#include "fuzz_common.hpp"
#include "io/session_json.hpp"
#include "ulna/hand/glove.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ulna::hand::GloveMapper glove(ulna::hand::builtin_layout("cyberglove-22"), ulna::hand::ulna_hand_map());
  std::istringstream in(ulna::fuzz::text(data, size));
  std::vector<std::string> errors;
  try {
    const ulna::Session s = ulna::io::read_session(in, &errors, &glove);
    for (std::size_t i = 1; i < s.events.size(); ++i) {
      if (s.events[i].t < s.events[i - 1].t) __builtin_trap();  // in time order
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
