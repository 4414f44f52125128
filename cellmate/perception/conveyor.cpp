// cellmate/perception/conveyor.cpp — seed 000, §3.1 "Conveyor Localization" (see conveyor.hpp).
#include "cellmate/perception/conveyor.hpp"

#include <cmath>
#include <exception>

#include <opencv2/calib3d.hpp>

namespace cellmate::perception {

int aruco_dictionary(std::string_view name) noexcept {
  if (name == "aruco_4x4_50") return cv::aruco::DICT_4X4_50;
  if (name == "aruco_5x5_100") return cv::aruco::DICT_5X5_100;
  if (name == "aruco_6x6_250") return cv::aruco::DICT_6X6_250;
  if (name == "apriltag_36h11") return cv::aruco::DICT_APRILTAG_36h11;
  return -1;
}

Status validate(const ConveyorLocalizerParams& p) {
  auto bad = [](const char* m) { return Status(make_error(ErrorCode::kInvalidArgument, m)); };
  if (p.dictionary < cv::aruco::DICT_4X4_50 || p.dictionary > cv::aruco::DICT_APRILTAG_36h11)
    return bad("conveyor localizer: dictionary is not a cv::aruco::PREDEFINED_DICTIONARY_NAME");
  if (!(std::isfinite(p.marker_side_m) && p.marker_side_m > 0))
    return bad("conveyor localizer: marker_side_m must be finite and > 0");
  if (!p.marker_T_grasp.matrix().allFinite()) return bad("conveyor localizer: marker_T_grasp must be finite");
  if (!(std::isfinite(p.max_reprojection_error_px) && p.max_reprojection_error_px > 0))
    return bad("conveyor localizer: max_reprojection_error_px must be finite and > 0");
  const int n = cv::aruco::getPredefinedDictionary(p.dictionary)->bytesList.rows;
  if (p.marker_id < 0 || p.marker_id >= n) return bad("conveyor localizer: marker_id not in the dictionary");
  return {};
}

const char* to_string(ConveyorStatus s) noexcept {
  switch (s) {
    case ConveyorStatus::kFound:
      return "found";
    case ConveyorStatus::kNotFound:
      return "not found";
    case ConveyorStatus::kBadPose:
      return "bad pose";
    case ConveyorStatus::kInvalidInput:
      return "invalid input";
  }
  return "invalid input";
}

Result<ConveyorLocalizer> ConveyorLocalizer::create(const ConveyorLocalizerParams& params) {
  if (Status s = validate(params); !s) return s.error();
  ConveyorLocalizer c;
  c.p_ = params;
  c.dict_ = cv::aruco::getPredefinedDictionary(params.dictionary);
  c.det_params_ = cv::aruco::DetectorParameters::create();
  // Sub-pixel corners: the pose is only as good as the corners (5 mm at 0.5 m needs < 0.5 px).
  if (params.subpixel_corners) c.det_params_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  return c;
}

const ConveyorDetection& ConveyorLocalizer::detect(const GreySpan& grey, const PinholeCamera& cam) noexcept {
  out_.found = false;
  out_.markers_seen = 0;
  out_.reprojection_error_px = 0;
  auto fail = [&](ConveyorStatus s, const char* why) -> const ConveyorDetection& {
    out_.status = s;
    out_.reason = why;
    return out_;
  };
  if (!cam.valid()) return fail(ConveyorStatus::kInvalidInput, "camera intrinsics or pose invalid");
  if (grey.empty() || grey.width != cam.width || grey.height != cam.height)
    return fail(ConveyorStatus::kInvalidInput, "grey image empty or not the camera's size");
  try {
    const cv::Mat img(grey.height, grey.width, CV_8UC1, const_cast<std::uint8_t*>(grey.data));
    cv::aruco::detectMarkers(img, dict_, corners_, ids_, det_params_, rejected_);
    out_.markers_seen = int(ids_.size());
    int k = -1;
    for (std::size_t i = 0; i < ids_.size(); ++i)
      if (ids_[i] == p_.marker_id) {
        if (k >= 0) return fail(ConveyorStatus::kNotFound, "the marker id is seen more than once (ambiguous)");
        k = int(i);
      }
    if (k < 0) return fail(ConveyorStatus::kNotFound, "marker id not in view");
    // IPPE_SQUARE's corner order is ArUco's: top-left, top-right, bottom-right, bottom-left (marker frame y up).
    const double h = 0.5 * p_.marker_side_m;
    const cv::Point3d obj[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    const std::vector<cv::Point2f>& c = corners_[std::size_t(k)];
    if (c.size() != 4u) return fail(ConveyorStatus::kBadPose, "marker without four corners");
    const cv::Point2d img_pts[4] = {c[0], c[1], c[2], c[3]};
    const cv::Matx33d K = cam.opencv_camera_matrix();
    cv::Vec3d rvec, tvec;
    const bool ok = cv::solvePnP(cv::Mat(4, 1, CV_64FC3, const_cast<cv::Point3d*>(obj)),
                                 cv::Mat(4, 1, CV_64FC2, const_cast<cv::Point2d*>(img_pts)), K, cv::noArray(), rvec,
                                 tvec, false, cv::SOLVEPNP_IPPE_SQUARE);
    if (!ok || !std::isfinite(rvec[0] + rvec[1] + rvec[2] + tvec[0] + tvec[1] + tvec[2]))
      return fail(ConveyorStatus::kBadPose, "solvePnP failed");
    cv::Matx33d rm;
    cv::Rodrigues(rvec, rm);
    Iso3 ctm = Iso3::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) ctm.linear()(i, j) = rm(i, j);
      ctm.translation()[i] = tvec[i];
    }
    // Reprojection error by hand (no temporary vectors).
    double sq = 0;
    for (int i = 0; i < 4; ++i) {
      const Vec3 pc = ctm * Vec3(obj[i].x, obj[i].y, obj[i].z);
      const double u = K(0, 0) * pc.x() / pc.z() + K(0, 2), v = K(1, 1) * pc.y() / pc.z() + K(1, 2);
      sq += (u - img_pts[i].x) * (u - img_pts[i].x) + (v - img_pts[i].y) * (v - img_pts[i].y);
    }
    out_.reprojection_error_px = std::sqrt(sq / 4);
    if (!(tvec[2] > 0)) return fail(ConveyorStatus::kBadPose, "marker pose behind the camera");
    if (!(out_.reprojection_error_px <= p_.max_reprojection_error_px))
      return fail(ConveyorStatus::kBadPose, "corner reprojection error above max_reprojection_error_px");
    out_.camera_T_marker = ctm;
    out_.world_T_marker = cam.world_T_camera * ctm;
    out_.world_T_grasp = out_.world_T_marker * p_.marker_T_grasp;
  } catch (const std::exception&) {
    return fail(ConveyorStatus::kInvalidInput, "OpenCV raised an exception");
  }
  out_.found = true;
  return fail(ConveyorStatus::kFound, "marker found");
}

}  // namespace cellmate::perception
