// cellmate/sim/markers.hpp — fiducial marker textures (ArUco, AprilTag 36h11) for the plates the world builder
// puts in a scene, printed on a box geom's +z face (texture convention in appearance.hpp).
//
// Sizes: `side_m` is the side of the marker's outer black square — what cv::aruco::estimatePoseSingleMarkers'
// markerLength and apriltag's tagsize mean. The texture adds a white quiet zone around it (1 bit for ArUco, the
// family's own white border for AprilTag: 1 bit for 36h11), so the plate the texture covers is larger:
// plate_side_m = side_m · total_bits / black_bits (ArUco 4x4: 8/6, 5x5: 9/7, 6x6: 10/8; AprilTag 36h11: 10/8).
// Marker frames as the detectors report them, relative to the plate geom's frame (origin at the +z face centre):
// OpenCV ArUco: x = +x, y = +y, z = +z (out of the face); AprilTag (estimate_tag_pose): x = +x, y = −y, z = −z.
//
// Detection from RayCaster grey images (tests/sim/test_camera.cpp, 640×480, f = 600 px, marker 0.5 m away,
// tilted 25°): ArUco 4x4_50 (6 cm) pose within 0.85 mm / 0.37° with RenderOptions::grey_supersample = 2 but
// 3.9 mm / 0.5° with one ray per pixel (hard, pixel-quantized edges bias the sub-pixel corners); AprilTag 36h11
// (8 cm) within 0.2 mm / 0.1° either way. Use grey_supersample = 2 for cameras that estimate marker poses.
#pragma once

#include "cellmate/core/result.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/appearance.hpp"

namespace cellmate::sim {

struct MarkerTexture {
  Texture texture;      ///< square, (total bits · pixels_per_bit)², white quiet zone included
  double plate_side_m;  ///< side of the face the texture must cover, m
};

/// The texture of marker `id` of `dict` with a black square of side `side_m` (m, > 0). Fails on an id outside
/// [0, dictionary_size(dict)) or pixels_per_bit outside [1, 64].
Result<MarkerTexture> marker_texture(io::MarkerDictionary dict, int id, double side_m, int pixels_per_bit = 8);

}  // namespace cellmate::sim
