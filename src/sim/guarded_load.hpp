// ulna — a model file is vetted before ulna's process compiles it (docs/hardening.md, "Models").
//
// MuJoCo's compiler is a third-party loader of untrusted files (MJCF, URDF and the meshes,
// height fields and textures they name): a crafted mesh index crashes it, a 10^5 x 10^5 height
// field in a 1 KB file asks for 40 GB, 600 000 geoms take minutes. So every model is first
// compiled in a child process under bounds — a wall-clock deadline, an address-space limit, no
// core file — and only a model that compiled there, within ulna's size limits, is loaded by the
// process itself. A crash, a timeout or an exhausted limit is a clear error naming the file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ulna::sim {

struct ModelLimits {
  std::uintmax_t max_file_bytes = 32u << 20;   ///< the model file itself: 32 MiB
  double max_seconds = 20.0;                   ///< the child's compile, wall clock [s]
  std::size_t max_memory_bytes = 1536u << 20;  ///< the child's new address space: 1.5 GiB
  int max_bodies = 5000;
  int max_geoms = 10000;
  int max_joints = 5000;
  long long max_mesh_vertices = 4'000'000;
  long long max_hfield_data = 16'000'000;     ///< height-field samples (floats)
  long long max_texture_bytes = 256ll << 20;  ///< every texture's RGB data, together
};

/// Checks `path` (an existing regular file within max_file_bytes) and compiles it with MuJoCo
/// in a bounded child process. Throws std::runtime_error naming the file and what is wrong:
/// not found, a directory, too large, MuJoCo's own error, a crash (the signal), a timeout, too
/// much memory, counts over the limits. A file vetted once (same size and modification time) is
/// not vetted again in this process. Sanitizer builds skip the address-space limit (their
/// shadow memory needs terabytes of it); the deadline still holds.
void vet_model_file(const std::string& path, const ModelLimits& limits = {});

/// MuJoCo's warnings and errors to stderr instead of MUJOCO_LOG.TXT in the working directory
/// (which would grow without bound): installed once, by the first vet or load.
void install_mujoco_message_handlers();

}  // namespace ulna::sim
