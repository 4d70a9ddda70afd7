// Shared by the libFuzzer targets (fuzz/README.md): the fuzzer's bytes as text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ulna::fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace ulna::fuzz
