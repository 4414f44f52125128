// cellmate/perception/apriltag_detector.cpp — see apriltag_detector.hpp.
#include "cellmate/perception/apriltag_detector.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace cellmate::perception {

struct AprilTagDetector::Lib {
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  ~Lib() {
    if (detector) apriltag_detector_destroy(detector);
    if (family) tag36h11_destroy(family);
  }
};

const char* validate_params(const AprilTagParams& p) noexcept {
  if (!(p.tag_size_m > 0) || !std::isfinite(p.tag_size_m)) return "apriltag: tag_size_m must be finite and > 0";
  if (!(p.quad_decimate >= 1.0f) || !std::isfinite(p.quad_decimate)) return "apriltag: quad_decimate must be >= 1";
  if (!(p.quad_sigma >= 0.0f) || !std::isfinite(p.quad_sigma)) return "apriltag: quad_sigma must be >= 0";
  if (!std::isfinite(p.min_decision_margin)) return "apriltag: min_decision_margin must be finite";
  if (p.max_hamming < 0 || p.max_hamming > 2) return "apriltag: max_hamming must be 0, 1 or 2";
  return nullptr;
}

AprilTagDetector::AprilTagDetector(const AprilTagParams& p) : p_(p), lib_(std::make_unique<Lib>()) {}
AprilTagDetector::AprilTagDetector(AprilTagDetector&&) noexcept = default;
AprilTagDetector& AprilTagDetector::operator=(AprilTagDetector&&) noexcept = default;
AprilTagDetector::~AprilTagDetector() = default;

Result<AprilTagDetector> AprilTagDetector::create(const AprilTagParams& p) {
  if (const char* why = validate_params(p)) return make_error(ErrorCode::kInvalidArgument, why);
  AprilTagDetector d(p);
  d.lib_->family = tag36h11_create();
  d.lib_->detector = apriltag_detector_create();
  if (!d.lib_->family || !d.lib_->detector) return make_error(ErrorCode::kInvalidArgument, "apriltag: out of memory");
  apriltag_detector_add_family_bits(d.lib_->detector, d.lib_->family, p.max_hamming);
  d.lib_->detector->quad_decimate = p.quad_decimate;
  d.lib_->detector->quad_sigma = p.quad_sigma;
  d.lib_->detector->refine_edges = p.refine_edges;
  d.lib_->detector->nthreads = 1;  // deterministic, and the simulator owns the cores
  return d;
}

TagResult AprilTagDetector::detect(const GreySpan& image, const PinholeCamera& camera, std::vector<TagDetection>& out) {
  out.clear();
  if (image.empty() || !camera.valid() || camera.width != image.width || camera.height != image.height)
    return TagResult::kInvalidInput;
  // Debian's libapriltag.so exports neither image_u8_create nor image_u8_destroy: wrap our own buffer.
  buffer_.assign(image.data, image.data + std::size_t(image.width) * std::size_t(image.height));
  image_u8_t im{image.width, image.height, image.width, buffer_.data()};
  zarray_t* dets = apriltag_detector_detect(lib_->detector, &im);
  const Mat3 face_R_lib = AngleAxis(M_PI, Vec3::UnitX()).toRotationMatrix();  // lib frame = face turned π about x
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(dets, i, &det);
    if (det->decision_margin < p_.min_decision_margin) continue;
    apriltag_detection_info_t info{det, p_.tag_size_m, camera.fx, camera.fy, camera.cx, camera.cy};
    apriltag_pose_t pose{nullptr, nullptr};
    const double err = estimate_tag_pose(&info, &pose);
    TagDetection t;
    t.id = det->id;
    t.hamming = det->hamming;
    t.decision_margin = det->decision_margin;
    t.pose_error = err;
    for (int c = 0; c < 4; ++c) t.corners[std::size_t(c)] = Vec2(det->p[c][0], det->p[c][1]);
    t.centre = Vec2(det->c[0], det->c[1]);
    Mat3 R;
    Vec3 p;
    for (int r = 0; r < 3; ++r) {
      p[r] = MATD_EL(pose.t, r, 0);
      for (int c = 0; c < 3; ++c) R(r, c) = MATD_EL(pose.R, r, c);
    }
    std::free(pose.R);  // matd_t is one calloc'ed block; matd_destroy is not exported
    std::free(pose.t);
    t.C_T_face.linear() = R * face_R_lib.transpose();
    t.C_T_face.translation() = p;
    t.world_T_face = camera.world_T_camera * t.C_T_face;
    if (t.C_T_face.matrix().allFinite()) out.push_back(t);
  }
  apriltag_detections_destroy(dets);
  std::sort(out.begin(), out.end(), [](const TagDetection& a, const TagDetection& b) { return a.id < b.id; });
  return TagResult::kOk;
}

const TagDetection* find_tag(const std::vector<TagDetection>& dets, int id) noexcept {
  for (const TagDetection& d : dets)
    if (d.id == id) return &d;
  return nullptr;
}

}  // namespace cellmate::perception
