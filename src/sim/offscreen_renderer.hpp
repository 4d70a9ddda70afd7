// ulna — headless rendering of the model's cameras: EGL (surfaceless Mesa on the CPU when
// there is no GPU) and MuJoCo's renderer into its offscreen buffer.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "ulna/robot.hpp"

namespace ulna::sim {

class OffscreenRenderer {
 public:
  /// Creates an EGL context and MuJoCo's render context for images of width x height.
  /// Uses EGL_PLATFORM=surfaceless unless the environment says otherwise. Throws
  /// std::runtime_error saying what failed (no EGL display, no OpenGL, buffer too small).
  OffscreenRenderer(const mjModel* m, int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }

  /// Renders fixed camera `camera_id` of the model into `out` (width x height).
  void render(const mjData* d, int camera_id, Image& out);

  /// Renders two cameras side by side into one image (2 width x height) with one read-back.
  void render_pair(const mjData* d, int left_id, int right_id, Image& side_by_side);

  /// Visibility options (geom groups etc.), applied to every render.
  mjvOption& options() noexcept { return option_; }

  /// GL vendor and renderer strings, e.g. "Mesa / llvmpipe (LLVM 15.0.6, 256 bits)".
  std::string gl_description() const;

 private:
  void make_current();
  void draw(const mjData* d, int camera_id, int x);
  void read(int w, int h, Image& out);

  struct Egl;
  std::unique_ptr<Egl> egl_;
  const mjModel* model_;
  int width_, height_;
  mjvScene scene_;
  mjrContext context_;
  mjvOption option_;
  mjvCamera camera_;
};

/// Splits a side-by-side image into its halves.
void split_pair(const Image& side_by_side, Image& left, Image& right);

/// Red-cyan anaglyph of a stereo pair (red from the left eye, green and blue from the right).
void anaglyph(const Image& left, const Image& right, Image& out);

}  // namespace ulna::sim
