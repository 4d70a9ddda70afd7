// Real operators (docs/operators.md): `ulna calibrate` (an operator's calibration from a
// session), `ulna retarget` (a session's joint targets, without simulating) and `ulna
// import-bvh` (motion capture to a session and the skeleton's calibration). Each returns its
// exit code (0, or 1 with the reasons on stderr).
#pragma once

#include <string>

#include "io/bvh.hpp"

namespace ulna::programs {

/// The calibration session at `session_path` to operator.json at `out_path`; 1 when the
/// sequence is not good enough (the reasons on stderr).
int run_calibrate(const std::string& session_path, const std::string& out_path);
/// A session on stdin to one line of joint targets per tracker time stamp on stdout.
int run_retarget(const std::string& model, const std::string& operator_path, const std::string& mode, double scale);
/// The BVH file at `path` to the session `out`, with the skeleton's calibration (`op_out`) and
/// the import's report (`report_path`) if named; `model` the robot for the clamped fractions.
int run_import_bvh(const std::string& path, const std::string& out, const std::string& op_out, const std::string& report_path,
                   const std::string& model, const io::BvhImportOptions& o);

}  // namespace ulna::programs
