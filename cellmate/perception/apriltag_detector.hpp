// cellmate/perception/apriltag_detector.hpp — AprilTag 36h11 detection and pose on a grey image (seed 003 §6).
//
// Seed 003 §6 localizes the cube to pick by "an Apriltag marker attached to it", detected in the camera image
// and then "projected in the worker arm reference frame" by the camera arm's forward kinematics. This module is
// the first half: libapriltag (Olson 2011; the library the seed's ROS stack uses) finds the tags and decodes
// their ids, and estimate_tag_pose() gives each tag's pose from its four corners, the tag size and the pinhole
// intrinsics: homography initialisation refined by orthogonal iteration, the second local minimum checked too
// (the one pose function Debian's libapriltag.so exports). Nothing here is hand-written vision: the module adapts
// cellmate's image views and frames to the library.
//
// Frames and units: the camera frame is OpenCV's optical frame (x right, y down, z forward); pixel edges at
// integer coordinates (cellmate/perception/depth.hpp), which is libapriltag's convention too, so cx, cy are passed
// unchanged. A detection's `C_T_face` is the tag's *face frame*: origin at the tag centre, x and y in the printed
// face (x towards the tag's right edge as printed, y towards its top), z out of the face — the frame of the
// plate's +z face in cellmate/sim/markers.hpp. (estimate_tag_pose's own frame is this one turned by π about x.)
// Tag size = side of the outer black square (m), as libapriltag and the simulator's marker plates define it.
//
// Real time: detect() allocates inside libapriltag (its quads and detections); call it outside a 1 kHz
// control step, at the camera rate.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/perception/depth.hpp"

namespace cellmate::perception {

struct AprilTagParams {
  double tag_size_m = 0.024;   ///< side of the black square, m (> 0)
  float quad_decimate = 1.0f;  ///< libapriltag: 1 = full resolution (small tags need it)
  float quad_sigma = 0.0f;     ///< libapriltag: Gaussian blur before the quad search (0 = none)
  bool refine_edges = true;    ///< libapriltag: snap the quad edges to strong gradients
  /// Detections with a lower decision margin (libapriltag's measure of how well the bits were read, 0…255)
  /// are dropped; partly hidden or blurred tags score low.
  double min_decision_margin = 20.0;
  int max_hamming = 1;  ///< bit errors corrected at most (0…2)
};

/// nullptr when usable, else a static one-line reason.
const char* validate_params(const AprilTagParams& p) noexcept;

struct TagDetection {
  int id = -1;
  int hamming = 0;                       ///< bit errors corrected
  double decision_margin = 0.0;          ///< libapriltag's decoding margin
  double pose_error = 0.0;               ///< estimate_tag_pose's object-space error (m²)
  std::array<Vec2, 4> corners{};         ///< pixels (edges at integers), libapriltag's order (counter-clockwise)
  Vec2 centre = Vec2::Zero();            ///< pixels
  Iso3 C_T_face = Iso3::Identity();      ///< face frame (see header) in the camera frame
  Iso3 world_T_face = Iso3::Identity();  ///< camera.world_T_camera · C_T_face
};

enum class TagResult : std::uint8_t { kOk, kInvalidInput };

class AprilTagDetector {
 public:
  static Result<AprilTagDetector> create(const AprilTagParams& params);
  AprilTagDetector(AprilTagDetector&&) noexcept;
  AprilTagDetector& operator=(AprilTagDetector&&) noexcept;
  ~AprilTagDetector();

  /// Every 36h11 tag in `image` above the margin, sorted by id. kInvalidInput (with `out` empty) for an
  /// empty image or a camera whose size does not match it or that is not valid().
  TagResult detect(const GreySpan& image, const PinholeCamera& camera, std::vector<TagDetection>& out);
  /// A view's image and camera (the frame's intrinsics and O_T_C).
  TagResult detect(const hal::ImageView& view, std::vector<TagDetection>& out) {
    return detect(grey_span(view), camera_from_view(view), out);
  }
  const AprilTagParams& params() const noexcept { return p_; }

 private:
  struct Lib;
  explicit AprilTagDetector(const AprilTagParams& p);
  AprilTagParams p_;
  std::unique_ptr<Lib> lib_;
  std::vector<std::uint8_t> buffer_;  // the image as libapriltag's mutable image_u8_t wants it
};

/// The detection of tag `id` in `dets`, or nullptr.
const TagDetection* find_tag(const std::vector<TagDetection>& dets, int id) noexcept;

}  // namespace cellmate::perception
