// calibration.yaml -> the files other tools read (docs/interop.md states
// each target's conventions):
//   dlt            11 DLT coefficients per camera, one column per camera (CSV), as
//                  DLTdv and easyWand write them, in DLTdv's 1-based pixels
//   anipose        aniposelib's calibration.toml (Rodrigues world->camera, OpenCV pixels)
//   pose2sim       Pose2Sim's Calib.toml (the same, metres, 4 distortion values)
//   ros            OUT/cam<i>.yaml camera_info per camera + OUT/extrinsics.yaml, the
//                  world -> cam<i>_optical_frame static transforms (a tf2_msgs/TFMessage)
//   opencv-stereo  R, T, E, F of a camera pair (cv::stereoCalibrate's), FileStorage YAML
// The calibration's own convention: x_cam = R x_world + t (metres), OpenCV pixels.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/calib/calibrate.h"
#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/io/interop_dltdv.h"

namespace vsn {

enum class ExportFormat { kDlt, kAnipose, kPose2Sim, kRos, kOpenCVStereo };

std::optional<ExportFormat> ExportFormatFromName(const std::string& name);
// "dlt, anipose, pose2sim, ros, opencv-stereo"
const char* ExportFormatNames();

struct ExportOptions {
  ExportFormat format = ExportFormat::kAnipose;
  int pair_first = -1;           // opencv-stereo: camera 1 (cv::stereoCalibrate's first camera)
  int pair_second = -1;          // ... and camera 2
  double units_per_metre = 1.0;  // lengths written: 1 = metres, 1000 = millimetres
  DltdvOrigin origin = DltdvOrigin::kTopLeft;  // dlt: the pixel convention of the coefficients
  // The calibration's world point (metres) that becomes the exported world's
  // origin (axes unchanged): X_out = X_world - world_origin. DLT needs an
  // origin off every camera's focal plane, which a reference-camera world is not.
  Eigen::Vector3d world_origin = Eigen::Vector3d::Zero();
};

// DLT coefficients L1..L11 of a camera's linear (pinhole) part:
//   x = (L1 X + L2 Y + L3 Z + L4) / (L9 X + L10 Y + L11 Z + 1)
//   y = (L5 X + L6 Y + L7 Z + L8) / (L9 X + L10 Y + L11 Z + 1)
// with (X, Y, Z) world coordinates in the output units and (x, y) DLTdv pixels
// (OpenCVToDltdv). False (with why) when the world origin lies in the camera's
// focal plane (the normalisation L12 = 1 is impossible).
bool DltCoefficients(const Camera& camera, const Rigid3d& cam_from_world, double units_per_metre,
                     DltdvOrigin origin, Eigen::Matrix<double, 11, 1>* L, std::string* why);
Eigen::Vector2d DltProject(const Eigen::Matrix<double, 11, 1>& L, const Eigen::Vector3d& X);

// cv::stereoCalibrate's outputs for cameras 1 and 2: x2 = R x1 + T (camera 1's
// frame to camera 2's, T in output units), E = [T]x R, F = K2^-T E K1^-1
// scaled to F(2,2) = 1 as OpenCV does (when F(2,2) != 0).
struct StereoExtrinsics {
  Eigen::Matrix3d R, E, F;
  Eigen::Vector3d T;
};
StereoExtrinsics StereoFromPoses(const Camera& cam1, const Rigid3d& cam1_from_world,
                                 const Camera& cam2, const Rigid3d& cam2_from_world,
                                 double units_per_metre);

// Writes `out` (a file; a folder for ros), atomically and as a whole. Cameras
// with calibrated: 0 are left out (a note says so), except for dlt and
// opencv-stereo, which refuse them. `notes` gets lines for the user (dropped
// distortion terms, skipped cameras). False with one line naming why;
// nothing written then.
bool ExportCalibration(const CalibrationResult& calibration, const ExportOptions& options,
                       const std::string& out, std::vector<std::string>* notes, std::string* error);

}  // namespace vsn
