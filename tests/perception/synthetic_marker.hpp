// tests/perception/synthetic_marker.hpp — the grey image of an ArUco marker lying on a plane, for the conveyor
// localizer's tests and the box-filling cell's rig: the marker texture (OpenCV draws it, a one-bit white quiet zone)
// warped by the plane homography into the camera, 4× supersampled and area-averaged, on a grey 110 background.
#pragma once

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <vector>

#include "cellmate/perception/depth.hpp"

namespace cellmate::perception::testing {

/// Marker `id` of OpenCV dictionary `dictionary`, black square `side` m, at world_T_marker (OpenCV marker frame), seen
/// by `cam`; `pixels_per_bit` of texture per marker bit. Row-major, cam.width × cam.height.
inline std::vector<std::uint8_t> render_aruco_marker(const PinholeCamera& cam, const Iso3& world_T_marker,
                                                     int dictionary, int id, double side, int pixels_per_bit) {
  const int ppb = pixels_per_bit;
  cv::Mat m;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(dictionary), id, 6 * ppb, m, 1);
  cv::Mat tex;
  cv::copyMakeBorder(m, tex, ppb, ppb, ppb, ppb, cv::BORDER_CONSTANT, cv::Scalar(255));
  const double n = tex.cols, plate = side * 8.0 / 6.0;
  // Texture pixel (x, y) (OpenCV: centres at integers, y down) → marker plane (X, Y) (y up).
  const cv::Matx33d A(plate / n, 0, plate / (2 * n) - plate / 2, 0, -plate / n, plate / 2 - plate / (2 * n), 0, 0, 1);
  const int s = 4;  // supersampling: OpenCV coords x' = s (x + 0.5) − 0.5
  const cv::Matx33d S(s, 0, 0.5 * (s - 1), 0, s, 0.5 * (s - 1), 0, 0, 1);
  const Iso3 c_T_m = cam.world_T_camera.inverse() * world_T_marker;
  const Mat3 r = c_T_m.linear();
  const Vec3 t = c_T_m.translation();
  const cv::Matx33d Rt(r(0, 0), r(0, 1), t.x(), r(1, 0), r(1, 1), t.y(), r(2, 0), r(2, 1), t.z());
  const cv::Matx33d H = S * cam.opencv_camera_matrix() * Rt * A;
  cv::Mat big, small;
  cv::warpPerspective(tex, big, cv::Mat(H), cv::Size(cam.width * s, cam.height * s), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(110));
  cv::resize(big, small, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  return std::vector<std::uint8_t>(small.datastart, small.dataend);
}

}  // namespace cellmate::perception::testing
