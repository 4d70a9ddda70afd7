#include "sim/offscreen_renderer.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace ulna::sim {
namespace {

std::string egl_error(const char* what) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s (EGL error 0x%x)", what, eglGetError());
  return buf;
}

}  // namespace

struct OffscreenRenderer::Egl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height)
    : egl_(std::make_unique<Egl>()), model_(m), width_(width), height_(height) {
  setenv("EGL_PLATFORM", "surfaceless", /*overwrite=*/0);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display) {
    egl_->display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  }
  if (egl_->display == EGL_NO_DISPLAY) egl_->display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (egl_->display == EGL_NO_DISPLAY) throw std::runtime_error(egl_error("no EGL display"));
  EGLint major = 0, minor = 0;
  if (!eglInitialize(egl_->display, &major, &minor)) {
    throw std::runtime_error(egl_error("cannot initialise EGL (is Mesa's libegl-mesa0 installed?)"));
  }
  const EGLint config_attribs[] = {EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_ALPHA_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_STENCIL_SIZE,
                                   8,
                                   EGL_COLOR_BUFFER_TYPE,
                                   EGL_RGB_BUFFER,
                                   EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_NONE};
  EGLConfig config;
  EGLint count = 0;
  if (!eglChooseConfig(egl_->display, config_attribs, &config, 1, &count) || count < 1) {
    throw std::runtime_error(egl_error("no EGL config with 8-bit RGBA, 24-bit depth and OpenGL"));
  }
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(egl_error("cannot bind the OpenGL API"));
  egl_->context = eglCreateContext(egl_->display, config, EGL_NO_CONTEXT, nullptr);
  if (egl_->context == EGL_NO_CONTEXT) throw std::runtime_error(egl_error("cannot create an EGL context"));
  make_current();

  mjv_defaultScene(&scene_);
  mjv_makeScene(m, &scene_, 4000);
  mjr_defaultContext(&context_);
  mjr_makeContext(m, &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) throw std::runtime_error("MuJoCo's offscreen buffer is not available");
  if (context_.offWidth < 2 * width || context_.offHeight < height) {
    throw std::runtime_error("the model's offscreen buffer (" + std::to_string(context_.offWidth) + " x " +
                             std::to_string(context_.offHeight) + ") is smaller than 2 x " + std::to_string(width) + " x " +
                             std::to_string(height) + ": raise <visual><global offwidth offheight>");
  }
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  camera_.type = mjCAMERA_FIXED;
}

OffscreenRenderer::~OffscreenRenderer() {
  if (egl_->context != EGL_NO_CONTEXT) {
    make_current();
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    eglMakeCurrent(egl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(egl_->display, egl_->context);
  }
}

void OffscreenRenderer::make_current() {
  if (!eglMakeCurrent(egl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_->context)) {
    throw std::runtime_error(egl_error("cannot make the EGL context current (surfaceless contexts needed)"));
  }
}

void OffscreenRenderer::draw(const mjData* d, int camera_id, int x) {
  if (camera_id < 0 || camera_id >= model_->ncam) throw std::runtime_error("no camera with id " + std::to_string(camera_id));
  camera_.fixedcamid = camera_id;
  mjv_updateScene(model_, const_cast<mjData*>(d), &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  const mjrRect viewport = {x, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
}

void OffscreenRenderer::read(int w, int h, Image& out) {
  out.width = w;
  out.height = h;
  out.rgb.resize(static_cast<std::size_t>(3) * w * h);
  const mjrRect viewport = {0, 0, w, h};
  mjr_readPixels(out.rgb.data(), nullptr, viewport, &context_);
  // OpenGL's row 0 is the bottom; ulna's images have row 0 at the top.
  const std::size_t row = static_cast<std::size_t>(3) * w;
  std::vector<std::uint8_t> tmp(row);
  for (int r = 0; r < h / 2; ++r) {
    std::uint8_t* a = out.rgb.data() + r * row;
    std::uint8_t* b = out.rgb.data() + (h - 1 - r) * row;
    std::memcpy(tmp.data(), a, row);
    std::memcpy(a, b, row);
    std::memcpy(b, tmp.data(), row);
  }
}

void OffscreenRenderer::render(const mjData* d, int camera_id, Image& out) {
  make_current();
  draw(d, camera_id, 0);
  read(width_, height_, out);
}

void OffscreenRenderer::render_pair(const mjData* d, int left_id, int right_id, Image& side_by_side) {
  make_current();
  draw(d, left_id, 0);
  draw(d, right_id, width_);
  read(2 * width_, height_, side_by_side);
}

std::string OffscreenRenderer::gl_description() const {
  const_cast<OffscreenRenderer*>(this)->make_current();
  using GetString = const unsigned char* (*)(unsigned int);
  auto get = reinterpret_cast<GetString>(eglGetProcAddress("glGetString"));
  if (!get) return "unknown";
  const auto *vendor = get(0x1F00), *renderer = get(0x1F01);
  return std::string(vendor ? reinterpret_cast<const char*>(vendor) : "?") + " / " +
         (renderer ? reinterpret_cast<const char*>(renderer) : "?");
}

void split_pair(const Image& pair, Image& left, Image& right) {
  const int w = pair.width / 2, h = pair.height;
  for (Image* img : {&left, &right}) {
    img->width = w;
    img->height = h;
    img->rgb.resize(static_cast<std::size_t>(3) * w * h);
  }
  const std::size_t row = static_cast<std::size_t>(3) * w;
  for (int r = 0; r < h; ++r) {
    const std::uint8_t* src = pair.rgb.data() + static_cast<std::size_t>(r) * 2 * row;
    std::memcpy(left.rgb.data() + r * row, src, row);
    std::memcpy(right.rgb.data() + r * row, src + row, row);
  }
}

void anaglyph(const Image& left, const Image& right, Image& out) {
  out.width = left.width;
  out.height = left.height;
  out.rgb.resize(left.rgb.size());
  for (std::size_t i = 0; i + 2 < left.rgb.size(); i += 3) {
    const auto lum = [](const std::uint8_t* p) {
      return static_cast<std::uint8_t>((299 * p[0] + 587 * p[1] + 114 * p[2]) / 1000);
    };
    out.rgb[i] = lum(&left.rgb[i]);
    out.rgb[i + 1] = right.rgb[i + 1];
    out.rgb[i + 2] = right.rgb[i + 2];
  }
}

}  // namespace ulna::sim
