#pragma once
/// @file
/// Camera image renderer of the simulator (DESIGN §6): ground/sky split at the horizon, the square
/// gate frame and the AprilTag at the landmark — or any number of gates and tags (SceneObject) —
/// seen through the camera model (plumb-bob, rational polynomial or equidistant fisheye lens).
///
/// **Landmark frame L** (DESIGN §2 only fixes "origin at the tag centre"; defined here, used by the
/// whole stack):
///   - origin at the tag centre; x_L and y_L lie in the tag plane, z_L is the plane normal;
///   - seen by a viewer facing the printed side with the tag upright, x_L points to the right and
///     y_L points down (the bitmap's column and row directions); z_L = x_L × y_L points INTO the
///     tag, away from that viewer, so the printed side faces -z_L;
///   - the tag corners in AprilTag's detection order are, in L (s = black-border edge
///   `tag_size_m`):
///     (-s/2, +s/2, 0), (+s/2, +s/2, 0), (+s/2, -s/2, 0), (-s/2, -s/2, 0) — exactly OpenCV's
///     SOLVEPNP_IPPE_SQUARE object points, so the PnP rotation/translation of the tag are
///     q_cl-frame = q_c L and p_c^{L} directly (and AprilTag's own pose, whose tag frame is the
///     same);
///   - default q_wl = (0.5, -0.5, 0.5, -0.5) (w, x, y, z): x_L = -y_W, y_L = -z_W, z_L = +x_W, i.e.
///     the tag stands upright and faces the start area (-x_W). It equals the default camera mount
///     q_bc, so a level camera with yaw 0 looking at it has C ≡ L up to translation.
///
/// The gate frame is a square of outer edge `gate_outer_m` with bars `gate_bar_m` wide, in the tag
/// plane and centred on the tag. The tag bitmap (AprilTag library, `apriltag_to_image`) includes
/// the white border outside the black border: for tag36h11 it is 10×10 cells of which the central
/// 8×8 form the black-border square of edge `tag_size_m`, so one cell is tag_size_m / 8 and the
/// bitmap spans 1.25 · tag_size_m. The gate opening between the tag board and the gate bars is
/// see-through. The back of the tag board (seen from +z_L) is a plain grey.
///
/// Geometry: pixel (u, v) has its centre at integer coordinates (OpenCV/AprilTag convention); the
/// image covers [-0.5, W-0.5] × [-0.5, H-0.5]. Every pixel is an inverse map: its footprint (four
/// corners, precomputed once through the undistortion of the camera model) is cast onto the ground
/// and landmark planes; pixels whose footprint lies in one constant-colour region take that colour,
/// the others (edges) are supersampled with a 21-point Fibonacci lattice (area anti-aliasing). With
/// a lens the same inverse map is exact for it (each pixel corner unprojected by inverting the
/// lens model: Newton on θ_d(θ) for the fisheye, so a fisheye images its whole field rather than
/// a remapped pinhole's; rays at 90° or more off the axis have no normalised coordinates and are
/// black); pixels the distortion
/// polynomial cannot reach (strong barrel folds over beyond its maximum radius) are black. Only
/// points with camera depth z_C > near_plane_m are drawn (nothing from behind the camera). The
/// landmark is always drawn over the ground/sky (it never hides behind the ground).
///
/// Not thread-safe (per-frame scratch buffers); use one renderer per thread.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/image_t.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::sim {

using model::Quat;
using model::Vec2;
using model::Vec3;

/// Scene appearance and image formation. Grey levels are scene radiance in digital numbers (DN)
/// before exposure: pixel = clamp(round(exposure_gain · level + exposure_offset_dn + noise)).
struct RenderParams {
  std::string tag_family = "tag36h11";
  int tag_id = 0;
  double tag_size_m = 1.0;
  double gate_outer_m = 2.0;
  double gate_bar_m = 0.2;

  double sky_level_dn = 200.0;
  double ground_level_dn = 90.0;
  double gate_level_dn = 60.0;
  double tag_black_level_dn = 20.0;
  double tag_white_level_dn = 240.0;
  double tag_back_level_dn = 150.0;

  double exposure_gain = 1.0;
  double exposure_offset_dn = 0.0;
  double noise_sigma_dn = 0.0;
  double blur_sigma_px = 0.0;
  double near_plane_m = 0.05;

  /// Declares every field once (key, range, description): params::loadParams, validate, toYaml.
  template <class V>
  void visit(V& v) {
    v.choice("tag_family", tag_family, {"tag36h11", "tag25h9", "tag16h5", "tagStandard41h12"},
             "AprilTag family of the rendered tag");
    v.field("tag_id", tag_id, 0, 1000000, "tag id in the family [-]");
    v.field("tag_size_m", tag_size_m, 0.01, 100.0,
            "black-border edge of the tag (AprilTag's tagsize) [m]");
    v.field("gate_outer_m", gate_outer_m, 0.0, 100.0,
            "outer edge of the square gate frame; 0 = no gate [m]");
    v.field("gate_bar_m", gate_bar_m, 0.0, 50.0, "width of the gate bars [m]");
    v.check("gate_bar_m", gate_outer_m <= 0.0 || 2.0 * gate_bar_m <= gate_outer_m,
            "must be at most gate_outer_m / 2");
    v.field("sky_level_dn", sky_level_dn, 0.0, 255.0, "sky radiance [DN]");
    v.field("ground_level_dn", ground_level_dn, 0.0, 255.0, "ground radiance [DN]");
    v.field("gate_level_dn", gate_level_dn, 0.0, 255.0, "gate bars [DN]");
    v.field("tag_black_level_dn", tag_black_level_dn, 0.0, 255.0, "black tag cells [DN]");
    v.field("tag_white_level_dn", tag_white_level_dn, 0.0, 255.0, "white tag cells [DN]");
    v.field("tag_back_level_dn", tag_back_level_dn, 0.0, 255.0, "back side of the tag board [DN]");
    v.field("exposure_gain", exposure_gain, 0.0, 100.0, "multiplies every level [-]");
    v.field("exposure_offset_dn", exposure_offset_dn, -255.0, 255.0, "added after the gain [DN]");
    v.field("noise_sigma_dn", noise_sigma_dn, 0.0, 100.0,
            "additive Gaussian pixel noise, 1-sigma; 0 = off [DN]");
    v.field("blur_sigma_px", blur_sigma_px, 0.0, 20.0,
            "Gaussian optical blur, 1-sigma; 0 = off [px]");
    v.field("near_plane_m", near_plane_m, 1e-4, 10.0,
            "nothing closer than this camera depth is drawn [m]");
  }
};

/// A planar object of the scene in its own frame L (the plane z_L = 0, axes as above): an
/// optional tag centred on L's origin (its board, the bitmap with its white border, 1.25 ·
/// tag_size_m for tag36h11) and an optional square gate frame centred on the same origin, bars
/// between the opening (edge gate_inner_m) and the outer edge (gate_outer_m). The single-landmark
/// scene is one object with both (SceneRenderer::landmarkObject); a gate with its tag on a panel
/// above the bar is two objects.
struct SceneObject {
  Vec3 p_w = Vec3::Zero();      ///< L's origin in W [m]
  Quat q_w = Quat::Identity();  ///< L -> W
  int tag_id = -1;              ///< -1: no tag
  double tag_size_m = 0.0;      ///< black-border edge [m]
  double gate_inner_m = 0.0;    ///< opening edge [m]
  double gate_outer_m = 0.0;    ///< outer edge; 0: no gate [m]
};

/// Per-frame switches (fault injection).
struct RenderOptions {
  bool draw_landmark = true;     ///< false: no scene object drawn (occlusion)
  bool blank = false;            ///< true: the whole frame is black (lens covered / camera fault)
  std::uint64_t noise_seed = 0;  ///< seed of this frame's pixel noise (deterministic)
};

/// Camera pose in W from the body pose and the camera mount: p_wc = p_wb + R_wb p_cb_b,
/// q_wc = q_wb ⊗ q_bc.
void cameraPoseFromBody(const Vec3& p_wb, const Quat& q_wb, const model::CameraMount& mount,
                        Vec3* p_wc, Quat* q_wc);

/// Tag corners in L, AprilTag detection order (= SOLVEPNP_IPPE_SQUARE object points) [m].
std::array<Vec3, 4> tagCornersInL(double tag_size_m);
/// Corners of a square of edge `edge_m` centred in the tag plane, same order as tagCornersInL.
std::array<Vec3, 4> squareCornersInL(double edge_m);

class SceneRenderer {
 public:
  /// Throws std::invalid_argument for an unknown family, an id outside the family or a gate that
  /// does not fit its bars (2 · gate_bar_m > gate_outer_m).
  explicit SceneRenderer(const model::CameraIntrinsics& intrinsics = model::CameraIntrinsics(),
                         const RenderParams& params = RenderParams());
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  const RenderParams& params() const { return p_; }
  const model::PinholeCamera& camera() const { return camera_; }

  /// Renders the frame seen by a camera at (p_wc, q_wc) [m, C -> W] with the landmark at
  /// (p_wl, q_wl) [m, L -> W] into `img`: fills width, height, stride (= width), format "mono8",
  /// intrinsics, distortion, size and data; leaves utime and seq untouched.
  void render(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl, image_t* img,
              const RenderOptions& options = RenderOptions());
  /// Convenience overload returning a new message (utime = seq = 0).
  image_t render(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl,
                 const RenderOptions& options = RenderOptions());
  /// Renders the objects of `scene` (any number of tags and gates) in painter's order: sorted by
  /// the distance of their origins from the camera, the farthest first, so that where objects
  /// overlap in the image the nearer one covers the farther. Throws std::invalid_argument for a
  /// tag id outside the family. The landmark overloads render {landmarkObject(p_wl, q_wl)}.
  void render(const Vec3& p_wc, const Quat& q_wc, const std::vector<SceneObject>& scene,
              image_t* img, const RenderOptions& options = RenderOptions());
  image_t render(const Vec3& p_wc, const Quat& q_wc, const std::vector<SceneObject>& scene,
                 const RenderOptions& options = RenderOptions());

  /// Builds the bitmap of tag `tag_id` now; throws std::invalid_argument for an id outside the
  /// family (render() would throw on the first frame otherwise).
  void loadTag(int tag_id) { bitmap(tag_id); }

  /// The single landmark of the params (DESIGN §6): tag render.tag_id of render.tag_size_m at L's
  /// origin inside the gate of gate_outer_m with bars gate_bar_m, L at (p_wl, q_wl).
  SceneObject landmarkObject(const Vec3& p_wl, const Quat& q_wl) const;

  /// True projected tag corners (distorted pixels, AprilTag order). Returns false when a corner is
  /// not in front of the camera (z_C <= near_plane_m); corners outside the image are still given.
  bool tagCornersPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl,
                    std::array<Vec2, 4>* corners_px) const;
  /// Projected tag centre [px]; false when behind the near plane.
  bool tagCenterPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl,
                   Vec2* center_px) const;
  /// Outer and inner gate corners (same order as the tag corners) [px]; false when any of them is
  /// behind the near plane or there is no gate.
  bool gateCornersPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl,
                     std::array<Vec2, 4>* outer_px, std::array<Vec2, 4>* inner_px) const;
  /// True when all four tag corners are in front of the camera and inside the image.
  bool tagInView(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl) const;
  /// The same for a tag of edge `tag_size_m` [m] with frame (p_wt, q_wt) [m, T -> W].
  bool tagInView(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wt, const Quat& q_wt,
                 double tag_size_m) const;
  /// True projected corners of a tag of edge `tag_size_m` with frame (p_wt, q_wt); as
  /// tagCornersPx above.
  bool tagCornersPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wt, const Quat& q_wt,
                    double tag_size_m, std::array<Vec2, 4>* corners_px) const;

  /// Number of tag bitmap cells per side (10 for tag36h11) and of black-border cells (8).
  int bitmapCells() const { return cells_; }
  int borderCells() const { return border_cells_; }

 private:
  bool projectL(const Vec3& p_L, const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                const Quat& q_wl, Vec2* px) const;
  /// Draws one object over frame_ (blending its anti-aliased edges over what is there).
  void drawObject(const SceneObject& obj, const Vec3& p_wc, const Quat& q_wc);
  /// The radiance bitmap of `tag_id` (cells_ × cells_, row-major, row = +y_L), built on first
  /// use; throws std::invalid_argument for an id outside the family.
  const std::vector<float>& bitmap(int tag_id);

  struct Family;

  model::CameraIntrinsics k_;
  model::PinholeCamera camera_;
  RenderParams p_;
  int width_ = 0, height_ = 0;
  int cells_ = 0, border_cells_ = 0;
  std::unique_ptr<Family> family_;
  std::map<int, std::vector<float>> bitmaps_;  // by tag id

  // Undistorted normalised coordinates of the pixel-corner grid (W+1)×(H+1), corner (i, j) at
  // pixel coordinates (i - 0.5, j - 0.5).
  std::vector<float> grid_x_, grid_y_;
  // Tiles of kTile×kTile pixels with the normalised bounding box of their corner-grid points.
  struct Tile {
    int u0, v0, u1, v1;            // pixel range [u0, u1) × [v0, v1)
    float xmin, xmax, ymin, ymax;  // normalised bbox
  };
  std::vector<Tile> tiles_;
  std::vector<int> dead_pixels_;  // pixels the distortion model cannot reach (rendered black)
  std::vector<float> frame_;      // W × H radiance scratch
  std::vector<float> noise_;      // Gaussian table (unit sigma)
};

}  // namespace pcvpc::sim
