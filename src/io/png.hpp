// Writing and reading 8-bit RGB PNG files (libpng).
#pragma once

#include <string>

#include "ulna/robot.hpp"

namespace ulna::io {

/// Writes `img` to `path`; returns "" or why it failed.
std::string write_png(const std::string& path, const Image& img);

/// Reads an 8-bit RGB (or RGBA, alpha dropped) PNG; returns "" or why it failed.
std::string read_png(const std::string& path, Image& img);

}  // namespace ulna::io
