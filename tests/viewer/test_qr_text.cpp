// The headset URL's QR code in the terminal (docs/xr.md, "The headset URL as a QR code"): the
// half-block text read back into modules here, drawn as an image and decoded by an independent
// reader (Debian's zbarimg, zbar-tools), must give the URL back.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "viewer/qr_text.hpp"

namespace {

using ulna::viewer::qr_available;
using ulna::viewer::qr_modules;
using ulna::viewer::qr_text;

const std::string kUrl = "https://192.168.1.20:8080/xr#token=0123456789abcdef0123456789abcdef";

// the text's characters back into rows of modules (true: dark), two rows a line
std::vector<std::vector<bool>> read_back(const std::string& text) {
  std::vector<std::vector<bool>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<bool> top, bottom;
    for (std::size_t i = 0; i < line.size();) {
      if (line[i] == ' ') {
        top.push_back(true);
        bottom.push_back(true);
        ++i;
        continue;
      }
      const std::string ch = line.substr(i, 3);  // U+2580, U+2584, U+2588: 3 bytes in UTF-8
      if (ch != "\u2580" && ch != "\u2584" && ch != "\u2588") throw std::runtime_error("unexpected character in: " + line);
      top.push_back(ch == "\u2584");
      bottom.push_back(ch == "\u2580");
      i += 3;
    }
    rows.push_back(top);
    rows.push_back(bottom);
  }
  return rows;
}

// rows as a binary PGM, `scale` pixels a module (dark 0, light 255)
void write_pgm(const std::filesystem::path& file, const std::vector<std::vector<bool>>& rows, int scale) {
  const int h = static_cast<int>(rows.size()), w = static_cast<int>(rows.front().size());
  std::ofstream f(file, std::ios::binary);
  f << "P5\n" << w * scale << ' ' << h * scale << "\n255\n";
  for (int y = 0; y < h * scale; ++y) {
    for (int x = 0; x < w * scale; ++x) f.put(rows[y / scale][x / scale] ? '\0' : '\xff');
  }
}

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  return out;
}

TEST(QrText, TheTerminalCodeIsTheModulesInHalfBlocksWithAQuietZone) {
  if (!qr_available()) GTEST_SKIP() << "built without libqrencode";
  const auto modules = qr_modules(kUrl);
  const auto rows = read_back(qr_text(kUrl));
  const int n = static_cast<int>(modules.size());
  ASSERT_EQ(static_cast<int>(rows.size()), n + 8 + (n % 2));  // 4 modules each side; an odd count padded light
  for (int y = 0; y < static_cast<int>(rows.size()); ++y) {
    ASSERT_EQ(static_cast<int>(rows[y].size()), n + 8) << "row " << y;
    for (int x = 0; x < n + 8; ++x) {
      const bool inside = x >= 4 && y >= 4 && x < n + 4 && y < n + 4;
      EXPECT_EQ(rows[y][x], inside && modules[y - 4][x - 4]) << "module " << x << ", " << y;
    }
  }
}

TEST(QrText, AnIndependentReaderDecodesTheUrl) {
  if (!qr_available()) GTEST_SKIP() << "built without libqrencode";
  if (!std::filesystem::exists("/usr/bin/zbarimg")) GTEST_SKIP() << "no /usr/bin/zbarimg (apt-get install zbar-tools)";
  const auto dir = std::filesystem::temp_directory_path() / ("ulna_qr_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "url.pgm";
  write_pgm(file, read_back(qr_text(kUrl)), 4);
  std::string out = run("/usr/bin/zbarimg --raw -q " + file.string() + " 2>/dev/null");  // stderr: ImageMagick's D-Bus notes
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  EXPECT_EQ(out, kUrl);
  std::filesystem::remove_all(dir);
}

TEST(QrText, TooLongATextIsAClearError) {
  if (!qr_available()) GTEST_SKIP() << "built without libqrencode";
  try {
    qr_modules(std::string(3000, 'a'));
    FAIL() << "3000 bytes encoded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("3000 bytes are too many"), std::string::npos) << e.what();
  }
  EXPECT_THROW(qr_modules(""), std::invalid_argument);
}

TEST(QrText, ABuildWithoutLibqrencodeSaysSo) {
  if (qr_available()) GTEST_SKIP() << "built with libqrencode";
  try {
    qr_text(kUrl);
    FAIL() << "a QR code without libqrencode";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("libqrencode"), std::string::npos) << e.what();
  }
}

}  // namespace
