// cellmate/sim/markers.cpp — marker bit patterns from the detectors' own libraries (OpenCV ArUco, libapriltag),
// scaled to textures by whole pixels per bit so that every bit edge falls on a texel edge.
#include "cellmate/sim/markers.hpp"

#include <apriltag/tag36h11.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/aruco.hpp>
#include <string>

namespace cellmate::sim {
namespace {

// Scales a bit grid (0/255 per bit, `bits` × `bits`, read through `bit(col, row)`) up by pixels_per_bit.
template <typename BitFn>
Texture upscale(int bits, int ppb, BitFn bit) {
  Texture t;
  t.width = t.height = bits * ppb;
  t.pixels.resize(std::size_t(t.width) * std::size_t(t.height));
  for (int r = 0; r < t.height; ++r) {
    for (int c = 0; c < t.width; ++c)
      t.pixels[std::size_t(r) * std::size_t(t.width) + std::size_t(c)] = bit(c / ppb, r / ppb);
  }
  return t;
}

}  // namespace

Result<MarkerTexture> marker_texture(io::MarkerDictionary dict, int id, double side_m, int pixels_per_bit) {
  if (id < 0 || id >= io::dictionary_size(dict))
    return make_error(ErrorCode::kInvalidArgument,
                      "marker_texture: id " + std::to_string(id) + " not in " + io::to_string(dict));
  if (!std::isfinite(side_m) || side_m <= 0)
    return make_error(ErrorCode::kInvalidArgument, "marker_texture: side must be finite and > 0");
  if (pixels_per_bit < 1 || pixels_per_bit > 64)
    return make_error(ErrorCode::kInvalidArgument, "marker_texture: pixels_per_bit must be in [1, 64]");

  if (dict == io::MarkerDictionary::kAprilTag36h11) {
    apriltag_family_t* fam = tag36h11_create();
    image_u8_t* im = apriltag_to_image(fam, id);
    const int total = int(fam->total_width), black = int(fam->width_at_border);
    Texture t = upscale(total, pixels_per_bit, [&](int c, int r) { return im->buf[r * im->stride + c]; });
    // Debian's libapriltag.so exports the detector API but not image_u8_destroy; the image comes from
    // image_u8_create, which callocs the buffer and the header separately.
    std::free(im->buf);
    std::free(im);
    tag36h11_destroy(fam);
    return MarkerTexture{std::move(t), side_m * total / black};
  }

  cv::aruco::PREDEFINED_DICTIONARY_NAME name = cv::aruco::DICT_4X4_50;
  if (dict == io::MarkerDictionary::kAruco5x5_100) name = cv::aruco::DICT_5X5_100;
  if (dict == io::MarkerDictionary::kAruco6x6_250) name = cv::aruco::DICT_6X6_250;
  const cv::Ptr<cv::aruco::Dictionary> d = cv::aruco::getPredefinedDictionary(name);
  const int black = d->markerSize + 2;  // data bits plus the 1-bit black border
  const int total = black + 2;          // plus a 1-bit white quiet zone each side
  cv::Mat bits;
  cv::aruco::drawMarker(d, id, black, bits, 1);  // one pixel per bit
  Texture t = upscale(total, pixels_per_bit, [&](int c, int r) -> std::uint8_t {
    if (c == 0 || r == 0 || c == total - 1 || r == total - 1) return 255;
    return bits.at<std::uint8_t>(r - 1, c - 1);
  });
  return MarkerTexture{std::move(t), side_m * total / black};
}

}  // namespace cellmate::sim
