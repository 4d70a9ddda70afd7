// BVH motion capture: read_bvh and import_bvh must return or throw std::runtime_error.
#include <sstream>
#include <stdexcept>

#include "fuzz_common.hpp"
#include "io/bvh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(ulna::fuzz::text(data, size));
  try {
    const ulna::io::Bvh b = ulna::io::read_bvh(in, "fuzz.bvh", size);
    ulna::io::BvhImportOptions o;  // the bone names of the bundled clip
    (void)ulna::io::import_bvh(b, o);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
