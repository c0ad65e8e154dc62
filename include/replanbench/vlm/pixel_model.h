// The pixel agent: the built-in `pixel` VLM configuration (`--vlm pixel`), labelled `[pixel]`, a
// classical perception baseline whose External Correction Model reads only pixels.
//
// What it reads is exactly what a VLM is sent: the system prompt, the user message's text parts
// and its RGB images (Request::user_content), plus Request::shown (the same prompt facts in
// structured form). It never reads Request::oracle (ground truth, the harness's image evidence),
// segmentation or label masks, allowed_ids or any simulator state. It uses the webcam's
// calibration (intrinsics and pose, as a calibrated classical system would) and the tool stand's
// catalogue (slot positions, handle colours, bit sizes), both from configs/pixel_checker.json.
//
//   - Selection: the perfect model's selector (perfect_model.h), which works from the prompt's
//     text alone.
//   - Internal: a prompt-only consistency check of the proposal against the instruction (every
//     proposed grasp moves the instructed way by the prompt's minimum fraction of the travel
//     range shown; the proposed tool is the one the instruction and the tools listed name).
//   - External (OpenCV): change detection between the before and after images; fixation: the
//     gripper (the dark component of the change) located in the before image and found again in
//     the after image by template matching, its image shift projected on the image direction of
//     the instructed axis (the camera's projection of the world direction at the gripper), YES
//     when it moved far enough that way, little across it, and kept its appearance; tools: each
//     driver told by its handle's colour, its stand slot checked, the held tool found below the
//     handover pose, YES when the tool the instruction asks for is held.
//
// Answers are chat-completions bodies (the same decoder and parser as real models); latency 0 s
// (modelled). Pure functions of the request and the calibration: thread-safe; nothing throws
// after the calibration is loaded.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/common/image.h"
#include "replanbench/common/pose.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

struct PixelTool {
  std::string name;                    // "driver_2"
  double size_mm = 0.0;                // the bit size
  std::array<double, 3> rgb{};         // the handle's colour, 0..1 (the MJCF's rgba)
  std::array<double, 3> p_W_handle{};  // the handle's centre in its slot, world frame, m
};

// A workpiece held along an instruction axis: its axis as a world segment (the fixture's layout).
struct PixelPiece {
  std::string name;
  int axis = 0;  // the instruction axis (0 = x, 1 = y, 2 = z) its instructions move along
  std::array<double, 3> from_W{}, to_W{};  // the ends of its axis, world frame, m
  // where the grip is read on the fingers' run along the line: its centre (a gripper across
  // the piece) or its end nearest `from_W` (a gripper along the piece: the fingertips)
  bool read_from_end = false;
};

// The camera and cell knowledge of a calibrated system (configs/pixel_checker.json).
struct PixelCalibration {
  // the webcam: MuJoCo's camera convention (looks along -z_C, +y_C up in the image)
  std::array<double, 3> p_WC{};    // position, world frame, m
  std::array<double, 6> xyaxes{};  // the camera's x and y axes in the world frame
  double fovy_deg = 45.0;          // vertical field of view; f = (h / 2) / tan(fovy / 2)
  // the prompt's direction convention and the instruction frame's axes in the world (rows)
  std::string convention;
  std::array<std::array<double, 3>, 3> instruction_rows{};
  double work_distance_m = 1.4;  // depth assumed for the gripper when projecting a direction
  // fixation thresholds, per instruction axis (x, y, z): the minimum shift along it, m
  std::array<double, 3> min_shift_m{0.015, 0.015, 0.015};
  double max_across_px = 4.0;      // the largest shift across the instructed direction, px
  double min_match = 0.75;         // the template match's normalised correlation
  double change_threshold = 30;    // grey-level difference counted as a change
  int min_change_px = 20;          // fewer changed pixels: nothing happened
  std::vector<PixelPiece> pieces;  // where the grasp is read along the piece
  double max_piece_change = 0.25;  // the share of the piece's line that may change (not held)
  double min_grip_kept = 0.5;      // the share of the grip's extent on the line kept after
  // tools
  std::vector<PixelTool> tools;
  std::array<double, 3> handover_min_W{};  // the box below the handover pose, world, m
  std::array<double, 3> handover_max_W{};
  double slot_full_fraction = 0.3;  // handle-coloured share of a slot's box for "in the slot"
  int held_min_px = 30;             // handle-coloured pixels in the handover box for "held"
  std::string source;               // the file it came from
};

// Loads the calibration strictly (InputError naming the file and JSON path).
PixelCalibration LoadPixelCalibration(const std::filesystem::path& file);
// configs/pixel_checker.json, loaded once per process.
const PixelCalibration& DefaultPixelCalibration();

// The webcam as a pinhole camera (MuJoCo's: the principal point at the image centre, square
// pixels) for an image of `width` x `height` pixels.
class PixelCamera {
 public:
  PixelCamera(const PixelCalibration& calibration, int width, int height);
  // The pixel (u right, v down) of a world point; nullopt behind the camera.
  std::optional<Vec3> Project(const Vec3& p_W) const;  // (u, v, depth)
  // The world point on the ray through pixel (u, v) at `depth` m in front of the camera.
  Vec3 BackProject(double u, double v, double depth) const;

 private:
  Vec3 p_WC_;
  Eigen::Matrix3d R_WC_;  // columns: the camera's x, y, z axes in the world
  double f_, cx_, cy_;
};

// The driver held in `image` (its slot empty and its handle's colour below the handover pose),
// or "" when none is.
std::string PixelHeldTool(const Image& image, const PixelCalibration& calibration);

// The External checker's reading of one request: the verdict and the measurements behind it.
struct PixelVerdict {
  bool yes = false;
  std::string reason;
  // fixation
  int changed_px = 0;
  double along_px = 0, across_px = 0, along_m = 0, match = 0;
  double piece_change = 0, grip_kept = 0;
  // tools
  std::string held_before, held_after, expected;
};
PixelVerdict PixelExternal(const Request& request, const PixelCalibration& calibration);

// The wire body (chat.completion JSON) the pixel agent returns for `request`.
std::string PixelModelBody(const Request& request, const PixelCalibration& calibration);

}  // namespace replanbench::vlm
