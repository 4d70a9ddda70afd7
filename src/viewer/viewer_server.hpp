// ulna's viewer: a small HTTP and WebSocket server (Boost.Beast) for the operator's view.
// Read-only by default; control (pause, e-stop) only with --allow-control and the token.
// It runs on its own threads, never in the control cycle.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ulna::viewer {

class ViewerServer {
 public:
  struct Options {
    std::string address = "127.0.0.1";  ///< loopback unless the user says otherwise
    unsigned short port = 8080;          ///< 0: any free port
    std::string web_dir;                 ///< index.html, app.js, three.module.js, three.core.js
    bool allow_control = false;
    std::string token;                   ///< required by /control when allow_control
  };

  ViewerServer(Options options, std::string model_json);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  /// Binds and starts serving; throws std::runtime_error saying why it cannot.
  void start();
  void stop() noexcept;
  unsigned short port() const noexcept;
  std::string url() const;

  /// The latest state (a JSON object with "t"), streamed to /ws at about 30 Hz.
  void publish_state(std::string json);
  /// The latest stereo frame (JPEG), streamed to /ws as binary messages.
  void publish_frame(std::vector<std::uint8_t> jpeg);

  long clients() const noexcept;
  long messages_sent() const noexcept;

  std::atomic<bool> estop_requested{false};
  std::atomic<bool> pause_requested{false};

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A fresh random token for --allow-control.
std::string make_token();

/// JPEG-encodes an RGB image (row 0 at the top).
std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* rgb, int width, int height, int quality = 80);

}  // namespace ulna::viewer
