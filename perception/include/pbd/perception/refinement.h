// pbd/perception/refinement.h -- ICP refinement of an object landmark (beyond the paper).
//
// The paper re-detects a landmark as the bounding box of what the sensor sees now; the
// box centre of a partial view moves with the viewpoint and the object's pose, and all
// 17 of its failed executions were such offsets. pbd instead aligns the landmark's
// model (its points recorded at demonstration, in the landmark frame) to the cluster
// seen now. The refined pose places the demonstration's landmark frame on the object
// as it is now, so the landmark origin is at the same object-fixed place as at the
// demonstration, whatever the viewpoint.
//
// Method: point-to-plane ICP (Chen & Medioni 1992) whose every step is a robust
// non-linear least-squares problem (Huber loss; Gauss-Newton in closed form, or Ceres;
// correspondences by nearest neighbour within a distance that halves each time ICP has
// converged at it, and whose model and target normals agree). Planar mode
// (default): the object rests on the table, so only x, y and yaw change and the
// landmark keeps the height above the table it had at demonstration. Initial guesses:
// the box found now, turned by every yaw the footprint cannot tell apart (a half turn
// for a rectangle, quarter turns when near square); the best fit wins. The fitness is
// the mean of two inlier fractions (model points within `inlier_distance` of the
// current cluster, and cluster points within it of the placed model).
//
// Choosing among hypotheses, and rejecting: the fitness alone is biased by what each
// view could see (a half-turned box puts the demonstration's visible sides where sides
// are visible now, and wins over the right pose, whose sides are hidden now). So each
// pose is first scored by top-view agreement: seen from above (the head camera looks
// down on the table), per grid cell the highest point of the placed model and of the
// current cluster, compared only where both have one; the fraction of such cells whose
// heights agree. Agreement decides when it differs by more than agreement_tolerance
// (more than its noise); otherwise the fitness, then the residual. A refinement is
// rejected (the best starting guess kept) when its final score is worse than that
// guess's: agreement lower by more than agreement_tolerance, or no higher and a
// fitness lower by more than reject_tolerance.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "pbd/core/landmark.h"
#include "pbd/core/se3.h"
#include "pbd/perception/turn_cue.h"

namespace pbd::perception {

struct RefinementOptions {
  // x, y, yaw only (true) or all 6 degrees of freedom.
  bool planar = true;
  // ICP iterations (correspondences found anew each time) per hypothesis. Default 60.
  int max_iterations = 60;
  // Correspondence distance: starts at `initial` and halves, down to `final`, each time
  // ICP has converged at the current one (coarse to fine). The initial value covers
  // the box-centre offsets of partial views (a few cm). Defaults 0.03, 0.008 m.
  double initial_correspondence_distance = 0.03;
  double final_correspondence_distance = 0.008;
  // Huber loss scale (m): residuals beyond this count linearly. Default 0.002 m (about
  // 1.5 sigma of Kinect depth noise at 1 m, Nguyen et al. 2012; a voxel centroid
  // averages several returns): on seed 7 (tuning) it gave median yaw 0.198 -> 0.180 deg
  // and position 0.274 -> 0.266 mm against the earlier 0.004 m (perception/README.md).
  double loss_scale = 0.002;
  // Planar mode: weight of the in-plane (point-to-point) part of each residual next to
  // the point-to-plane part (1). 0 = pure point-to-plane.
  double point_to_point_weight = 0.3;
  // Planar mode: the in-plane part only across face borders (the target point's edge
  // direction, see refinement.cpp EdgeResidual) instead of point-to-point (false: the
  // earlier point-to-point in-plane part). A point is on a border when its offset from
  // its normal_radius neighbourhood's centroid exceeds edge_threshold * normal_radius
  // (a half disc's centroid: 0.42 r). Default false: on the tuning set (seed 11) it
  // helped (0.25 -> 0.21 mm), on seed 7 and seed 2026 it was equal in the medians and
  // worse in the tails (p90, one 248 mm outlier) than point-to-point (perception/README.md).
  bool edge_in_plane = false;
  double edge_threshold = 0.2;
  // Normals (model and target): PCA of the points within this radius. Default 0.012 m.
  double normal_radius = 0.012;
  // A correspondence whose model and target normals differ by more than this is not
  // used: it pairs a face seen at the demonstration but hidden now with another face.
  // Default 45 deg (faces of boxes are 90 deg apart; PCA normals of Kinect noise
  // scatter by far less).
  double max_normal_angle_deg = 45.0;
  // Fitness: model points within this distance of the current cluster.
  double inlier_distance = 0.006;
  // Model points used (a deterministic stride subsample above this).
  int max_model_points = 800;
  // A refinement is rejected when its fitness ends below the initial guess's by more
  // than this (noise moves the inlier fractions by ~0.1%) without a gain in top-view
  // agreement. Default 0.002.
  double reject_tolerance = 0.002;
  // Top views (see the file comment): grid cell on the table plane and the height
  // difference up to which two views agree in a cell. Defaults 0.005 m (about one
  // voxel of segmentation plus noise), 0.006 m (3 sigma of Kinect depth noise at 1 m).
  double top_view_cell = 0.005;
  double top_view_tolerance = 0.006;
  // Agreements closer than this count as equal (then the fitness decides). Default
  // 0.1, from measurements on the simulated head Kinect (tests/execution/
  // icp_refiner_test.cpp): where the top view tells the turns apart (a box with a knob)
  // the right hypothesis agrees by 0.17-0.2 more (0.93-0.95 against 0.73-0.76); where it
  // cannot (a plain box's half turn) the agreements differ by noise, up to 0.056 over
  // 10 pick-and-place trials, and the fitness must decide (0.97 against 0.69 there).
  // At 0.02 that noise picked the half turn in 4 of 10 of those trials.
  double agreement_tolerance = 0.1;
  // Try the yaws the box cannot tell apart.
  bool yaw_hypotheses = true;
  // Footprints whose sides differ by less than this fraction count as square.
  double square_tolerance = 0.25;
  // Converged at a correspondence distance when an iteration moves less than this (m, rad).
  double convergence_translation = 1e-5;
  double convergence_rotation = 1e-5;
  // When > 0, instead: converged when the increment moves no model point by more than
  // this (m; translation + turn x the model's radius). Default 1e-4 m, 1/10 of the
  // Kinect's depth noise at 1 m: the turn-only test never fired on round objects (the
  // turn about their axis is free and creeps), which ran all max_iterations on each of
  // 4 hypotheses. 0: the translation/rotation test above.
  double convergence_displacement = 1e-4;
  // Symmetric point-to-plane (Rusinkiewicz 2019, "A symmetric objective function for
  // ICP", SIGGRAPH): each residual is measured along the sum of the model's and the
  // target's normals (signs made to agree) instead of the target's alone, so both
  // views' surface estimates count and a noisy or tilted target normal is averaged out.
  bool symmetric_normals = false;
  // Planar mode: the in-plane weight once the correspondence distance has reached its
  // final value (the fine pass); < 0: point_to_point_weight throughout.
  double final_point_to_point_weight = -1;
  // Planar mode: ICP also uses every model point on a side face (normal within 45 deg
  // of the table plane) or on a face border (edge_threshold), not only the stride
  // subsample of max_model_points: on large flat objects (a tray's top is ~6000 voxels)
  // the subsample keeps 1 in 7 of the points that constrain yaw. The fitness keeps the
  // subsample. Default true: on seed 7 (the tuning set, perception/README.md
  // 2026-12-18 icpyaw) median yaw of boxes, lunchboxes and trays 0.11-0.18 -> 0.08-0.11 deg.
  bool keep_constraining_points = true;
  // At most this many of those kept points (a deterministic stride over them above it);
  // 0: no limit. Fine models (segmentation.h, fine_model_grid) of round objects are
  // nearly all side points: thousands of them.
  int max_constraining_points = 0;
  // A hypothesis whose refined origin ends farther from where it started (the box found
  // now), in the table plane, than max_offset plus half the change of the footprint's
  // extent (demonstration box against the box now, per side; the box centre of a view
  // that hides part of the object is off by up to half the hidden part) is not eligible:
  // a larger move is ICP sliding to a wrong fit (a quarter-turned near-square box, a
  // cluster that overlaps little of the model). When no hypothesis is eligible the
  // refinement is rejected (the box kept, rejected_far). 0: no guard. Default 0.008 m:
  // about 3x the box centre's p90 error (2.6 mm on seed 7); on seed 7 the refinements
  // that moved farther than that without a change of extent were all wrong (quarter
  // turns 30-36 mm, a tray 15 mm, a sponge 10.5 mm; perception/README.md).
  double max_offset = 0.008;
  // How each ICP iteration's planar problem is solved: kGaussNewton (default), the 3x3
  // normal equations in closed form, reweighted for the Huber loss (the same robust cost
  // as Ceres' HuberLoss: refinement.cpp solvePlanarGaussNewton); kCeres, Ceres'
  // Levenberg-Marquardt with DENSE_QR (the solver before; a ceres::Problem built anew each
  // iteration cost about a quarter of the ICP's time). The 6-DoF mode always uses Ceres.
  // solver_iterations: steps per ICP iteration (default 4, as Ceres had).
  enum class Solver { kGaussNewton, kCeres };
  Solver solver = Solver::kGaussNewton;
  int solver_iterations = 4;
  // The Gauss-Newton steps of one ICP iteration stop early once a step moves the model
  // by less than this (m; translation + turn x the model's radius): the later steps only
  // re-weight the Huber loss and correct the turn's linearisation, by less than the
  // convergence test (convergence_displacement) resolves. 0: the solver_iterations steps
  // (a step below 1e-12 still stops). Default 0: 1e-5 m (a tenth of
  // convergence_displacement) took 8.8% of refineLandmark's instructions off on seed 7 (the
  // tuning set, 836 object views) with its medians and p90s within 1%, but moved the real
  // D435 tray's multi-view ICP spread median 9.61 -> 10.45 mm (+8.7%), outside the 5% the
  // ICP's accuracy is held to (docs/latency.md); 1e-6 m saved 3.8% on seed 7.
  double solver_step_tolerance = 0.0;
  // While the correspondence distance is above its final value, ICP uses the fitness
  // subsample (max_model_points) only; the constraining points (keep_constraining_points)
  // join at the final distance. Default false: on seed 7 (the tuning set, 836 object
  // views, docs/latency.md) it halved the median ICP time (78 -> 43 ms) but put the p90
  // position error 5.9% and the rejections 25% above the solver before (28 -> 35), where
  // off they stay within 3.2% (31 rejected).
  bool coarse_subsample = false;
  // The convergence test above the final distance (m, as convergence_displacement); <= 0:
  // convergence_displacement. And at most coarse_max_iterations iterations at each
  // distance above the final one (0: no limit).
  double coarse_convergence_displacement = 0;
  int coarse_max_iterations = 0;
  // Yaw hypotheses screened by a cheap score before the full solve: each hypothesis is
  // scored at its starting pose (the fitness and top-view agreement of the box now turned
  // by it, one pass over the fitness subsample), and only those whose starting fitness is
  // within screen_fitness_margin of the best starting fitness (or whose agreement is
  // higher than the best's by more than agreement_tolerance) get ICP. The box found now
  // is within a few degrees of the object's yaw modulo the turns its footprint cannot
  // tell apart (box-centre yaw p90 2.7 deg on seed 7), so the right turn starts near its
  // final fit, and a turn that starts far below it slid towards the right one in the
  // measured runs, at up to max_iterations iterations (docs/latency.md). When every
  // screened-in hypothesis moves too far (max_offset), the screened-out ones are tried
  // too. screen_fitness_margin <= 0: every hypothesis gets ICP (the behaviour before).
  // Default 0.15, chosen on seed 7 (docs/latency.md).
  double screen_fitness_margin = 0.15;
  // Hypotheses pruned between the coarse distances and the final one: every screened-in
  // hypothesis is refined at the distances above final_correspondence_distance, then
  // only those whose fit there is not clearly worse than the best one's (top-view
  // agreement lower by more than agreement_tolerance, or fitness lower by more than this
  // margin) go on to the final distance, from where the coarse passes left them. The
  // final distance's passes over every ICP point are most of a hypothesis's cost.
  // <= 0: every hypothesis runs to the end (the behaviour before). Default 0.
  double prune_fitness_margin = 0;
  // Planar mode, round models: a model whose side points' normals, seen from above, all
  // point at one vertical axis (a cup, bowl, jar, bottle, plate: a surface of revolution)
  // is the same object under any turn about it, so its yaw hypotheses are equivalent: only
  // the best start among the screened-in ones gets ICP (the others only when it moves too
  // far, max_offset); its ICP converges when a step moves the axis by less than a tenth of
  // convergence_displacement, whatever the turn about it does (free: the in-plane term made it
  // creep for up to max_iterations iterations on each of 4 hypotheses; docs/latency.md).
  // Round: the RMS distance of the side points' normal lines (table plane) from their least-
  // squares common point is below round_axis_tolerance times their mean distance from it, and
  // the normals span enough directions to fix the point (one flat face does not). <= 0: none
  // is round (the behaviour before). Default 0.1: on seed 7 (the tuning set) the ratio was
  // 0.042-0.088 for the 42 round demonstrated models, 0.38-0.53 for the 11 others.
  double round_axis_tolerance = 0.1;
  // A second look at the refined hypotheses a half turn apart by a finer top view
  // (turn_cue.h); off by default. On: every yaw hypothesis is refined (no screening).
  TurnCueOptions turn_cue;
  bool IsValid(std::string* why = nullptr) const;
};

namespace detail {
struct IcpModel;
}

// The demonstration model as ICP uses it: the landmark's points, their fitness
// subsample, PCA normals and the side-face and border points ICP keeps. It depends on
// the landmark's points and on the options that shape it (planar, max_model_points,
// normal_radius, keep_constraining_points, max_constraining_points, edge_threshold,
// round_axis_tolerance), not
// on what is seen now, so a caller refining the same landmark in many frames prepares it
// once (at demonstration) and passes it to every refineLandmark call. Copies share the
// prepared data (immutable, safe to read from several threads).
class RefinementModel {
 public:
  RefinementModel() = default;
  // Empty (and a message in *why) when the landmark has fewer than 10 points or the
  // options are invalid.
  static RefinementModel prepare(const Landmark& demo, const RefinementOptions& options, std::string* why = nullptr);
  bool empty() const { return !model_; }
  // True when this model was prepared from options that shape it as `options` would.
  bool preparedFor(const RefinementOptions& options) const;
  // Model points (all, and those ICP matches).
  std::size_t points() const;
  std::size_t icpPoints() const;
  // True when the model is round (RefinementOptions::round_axis_tolerance).
  bool round() const;
  const detail::IcpModel& data() const { return *model_; }

 private:
  std::shared_ptr<const detail::IcpModel> model_;
};

struct RefinementResult {
  // The landmark's pose now (output frame of the current segmentation).
  Pose pose = Pose::Identity();
  // True when the ICP result was kept; false: `pose` is the best initial guess.
  bool refined = false;
  double initial_fitness = 0, fitness = 0;  // in [0, 1], see above
  double initial_agreement = 0, agreement = 0;  // top-view agreement in [0, 1], see above
  double initial_rmse = 0, rmse = 0;        // of the inliers, m
  int hypotheses = 0, best_hypothesis = 0, iterations = 0;
  // Hypotheses that got ICP (the others were screened out, screen_fitness_margin).
  int solved_hypotheses = 0;
  // The model is round (RefinementOptions::round_axis_tolerance).
  bool round_model = false;
  // Correspondences used in the best hypothesis's last ICP iteration.
  int correspondences = 0;
  // The kept pose's distance from the box found now, in the table plane (m).
  double offset = 0;
  // Hypotheses dropped by max_offset; true when that left none (refined = false).
  int far_hypotheses = 0;
  bool rejected_far = false;
  std::string message;
};

// `demo`: the landmark as recorded (model points in its frame). `current_box`: the
// matching landmark's box pose now. `target`: the current cluster's points (same frame
// as current_box). `up`, `table_offset`: the current table plane (up . p + offset = 0).
// `demo_height`: the demo landmark origin's height above its table at demonstration.
RefinementResult refineLandmark(const Landmark& demo, const Pose& current_box, const Eigen::Vector3d& current_dims,
                                const std::vector<Eigen::Vector3f>& target, const Eigen::Vector3d& up,
                                double table_offset, double demo_height, const RefinementOptions& options = {});
// The same with the model prepared beforehand (RefinementModel::prepare from `demo`); a
// model prepared with other shaping options than `options` is prepared anew.
RefinementResult refineLandmark(const RefinementModel& model, const Landmark& demo, const Pose& current_box,
                                const Eigen::Vector3d& current_dims, const std::vector<Eigen::Vector3f>& target,
                                const Eigen::Vector3d& up, double table_offset, double demo_height,
                                const RefinementOptions& options = {});

}  // namespace pbd::perception
