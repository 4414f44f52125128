// cellmate/perception/conveyor.hpp — the picking pose on the conveyor, from an ArUco marker.
//
// Seed 000, §3.1 "Conveyor Localization": the picking location is detected at every iteration by locating an
// ArUco marker stuck to the conveyor (the seed used the aruco_detect ROS package on the RGB stream), "therefore,
// a fixed transformation is applied to grasp the object properly".
//
// Here: cv::aruco::detectMarkers (dictionary and id from the parameters, sub-pixel corner refinement), then
// cv::solvePnP with SOLVEPNP_IPPE_SQUARE — the planar-square solver, which returns the pose directly from the four
// corners without the iterative solver's local minima — gives camera_T_marker; world_T_marker = world_T_camera ·
// camera_T_marker; world_T_grasp = world_T_marker · marker_T_grasp (the fixed transform).
//
// Marker frame (OpenCV's): origin at the centre of the black square, x to the marker's right, y up (towards its
// top edge), z out of the face; `marker_side_m` is the side of the black square (what sim::marker_texture calls
// side_m). The image is the simulator's grey image (depth.hpp conventions: OpenCV camera matrix cx − 0.5).
//
// A detection is rejected (kBadPose) when the corners' reprojection error exceeds max_reprojection_error_px —
// a partly occluded or motion-blurred marker gives a decodable id with bent corners.
// Allocation: cv::aruco allocates internally on every call (candidate contours, Ptr<> parameters); measured in
// tests/perception/test_conveyor.cpp, not claimed to be zero.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/perception/depth.hpp"

namespace cellmate::perception {

struct ConveyorLocalizerParams {
  int dictionary = cv::aruco::DICT_4X4_50;  ///< cv::aruco::PREDEFINED_DICTIONARY_NAME
  int marker_id = 0;
  double marker_side_m = 0.06;
  Iso3 marker_T_grasp = Iso3::Identity();  ///< the fixed marker-to-grasp transform
  bool subpixel_corners = true;
  double max_reprojection_error_px = 1.5;
};
Status validate(const ConveyorLocalizerParams& p);
/// OpenCV's predefined dictionary for a scenario's name of it ("aruco_4x4_50", "aruco_5x5_100", "aruco_6x6_250",
/// "apriltag_36h11"); -1 for any other name. Callers above perception need no OpenCV header.
int aruco_dictionary(std::string_view name) noexcept;

enum class ConveyorStatus : std::uint8_t { kFound, kNotFound, kBadPose, kInvalidInput };
const char* to_string(ConveyorStatus s) noexcept;

struct ConveyorDetection {
  bool found = false;
  ConveyorStatus status = ConveyorStatus::kNotFound;
  const char* reason = "no frame yet";
  Iso3 camera_T_marker = Iso3::Identity();
  Iso3 world_T_marker = Iso3::Identity();
  Iso3 world_T_grasp = Iso3::Identity();
  double reprojection_error_px = 0;  ///< RMS over the four corners
  int markers_seen = 0;              ///< of the dictionary, any id
};

class ConveyorLocalizer {
 public:
  static Result<ConveyorLocalizer> create(const ConveyorLocalizerParams& params);
  const ConveyorDetection& detect(const GreySpan& grey, const PinholeCamera& camera) noexcept;
  const ConveyorDetection& last() const noexcept { return out_; }
  const ConveyorLocalizerParams& params() const noexcept { return p_; }

 private:
  ConveyorLocalizer() = default;
  ConveyorLocalizerParams p_;
  ConveyorDetection out_;
  cv::Ptr<cv::aruco::Dictionary> dict_;
  cv::Ptr<cv::aruco::DetectorParameters> det_params_;
  std::vector<std::vector<cv::Point2f>> corners_, rejected_;
  std::vector<int> ids_;
};

}  // namespace cellmate::perception
