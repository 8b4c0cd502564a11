#include "pbd/core/frame_warnings.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "pbd/core/format.h"
#include "pbd/core/frame_assignment.h"
#include "pbd/core/option_check.h"

namespace pbd {
namespace {

// One arm's track through the action: where the gripper was and what it did.
struct ArmTrack {
  std::vector<std::optional<Eigen::Vector3d>> position;  // base frame; nullopt: frame unresolved
  std::vector<GripperState> gripper;
  std::vector<std::string> frame;
};

ArmTrack trackOf(const Action& action, Arm arm) {
  ArmTrack t;
  for (const auto& step : action.steps) {
    const ArmState& s = step.arm(arm);
    const std::optional<Pose> p = absolutePose(action, s);
    t.position.push_back(p ? std::optional<Eigen::Vector3d>(p->translation()) : std::nullopt);
    t.gripper.push_back(s.gripper);
    t.frame.push_back(s.frame);
  }
  return t;
}

bool isGrasp(const ArmTrack& t, std::size_t k) {
  return k > 0 && t.gripper[k] == GripperState::kClosed && t.gripper[k - 1] == GripperState::kOpen;
}
bool isRelease(const ArmTrack& t, std::size_t k) {
  return k > 0 && t.gripper[k] == GripperState::kOpen && t.gripper[k - 1] == GripperState::kClosed;
}

bool isBase(const std::string& frame) { return frame == kBaseLandmarkName; }

std::string centimetres(double metres) { return fixed(metres * 100.0, 0) + " cm"; }

std::string armStateLabel(std::size_t step, Arm arm) {
  return "Step " + std::to_string(step + 1) + ", " + toString(arm) + " arm";
}

// The landmark demonstration would assign at `position` among those not called `excluded`.
std::string nearestFrame(const Action& action, const Eigen::Vector3d& position, double d_max,
                         const std::string& excluded = {}) {
  std::vector<Landmark> candidates;  // name, type and pose: all assignFrame reads (not the model points)
  for (const auto& l : action.landmarks) {
    if (l.name == excluded) continue;
    Landmark c;
    c.name = l.name;
    c.type = l.type;
    c.pose = l.pose;
    candidates.push_back(std::move(c));
  }
  FrameAssignmentOptions o;
  o.d_max = d_max;
  return assignFrame(position, candidates, o);
}

double distanceToLandmark(const Action& action, const Eigen::Vector3d& position, const std::string& name) {
  return (findLandmark(action, name)->pose.translation() - position).norm();
}

FrameWarning makeWarning(std::size_t step, Arm arm, FrameWarningKind kind, std::string sentence,
                         const std::string& fix_frame) {
  FrameWarning w;
  w.step = step;
  w.arm = arm;
  w.kind = kind;
  w.sentence = armStateLabel(step, arm) + ": " + std::move(sentence);
  w.fix.kind = EditRequest::Kind::kChangeReferenceFrame;
  w.fix.step = step;
  w.fix.arm = arm;
  w.fix.frame = fix_frame;
  w.fix_label = isBase(fix_frame) ? "make absolute" : "relative to " + fix_frame;
  return w;
}

// What the gripper of one arm holds at each step: from a grasp of object O through its
// release and the open retreat after it (the steps that stay relative to O).
struct Carry {
  enum class Phase { kFree, kCarrying, kReleasing, kRetreating };
  Phase phase = Phase::kFree;
  std::string object;  // O; empty when kFree
  std::size_t grasp_step = 0;
  Eigen::Vector3d grasp_position = Eigen::Vector3d::Zero();
  // The release is farther than motion_radius from the grasp: the object was taken
  // somewhere. An object released where it was grasped (held in place, as a hand holds a
  // jar while the other unscrews its lid) stays where it started: steps relative to it
  // are then right.
  bool moved = false;
};

std::vector<Carry> carriesOf(const Action& action, const ArmTrack& t, const FrameWarningOptions& o) {
  std::vector<Carry> out(t.gripper.size());
  Carry now;
  for (std::size_t k = 0; k < t.gripper.size(); ++k) {
    if (isGrasp(t, k)) {
      now = Carry{};
      // An absolute grasp holds the landmark nearest it, if any is within d_max.
      if (t.position[k]) {
        const std::string held = isBase(t.frame[k]) ? nearestFrame(action, *t.position[k], o.d_max) : t.frame[k];
        if (!isBase(held)) now = Carry{Carry::Phase::kCarrying, held, k, *t.position[k]};
      }
      continue;  // the grasp itself is where the object is
    }
    if (now.phase == Carry::Phase::kCarrying && isRelease(t, k)) {
      now.phase = Carry::Phase::kReleasing;
    } else if (now.phase == Carry::Phase::kReleasing || now.phase == Carry::Phase::kRetreating) {
      // The retreat lasts while the arm stays in the released object's frame.
      now.phase = t.frame[k] == now.object ? Carry::Phase::kRetreating : Carry::Phase::kFree;
      if (now.phase == Carry::Phase::kFree) now.object.clear();
    }
    out[k] = now;
  }
  // Each carry learns whether its release moved the object (the release comes after the carry).
  for (std::size_t k = 0; k < out.size(); ++k) {
    if (out[k].phase != Carry::Phase::kReleasing || !t.position[k]) continue;
    const bool moved = (*t.position[k] - out[k].grasp_position).norm() > o.motion_radius;
    for (auto& c : out)
      if (c.phase != Carry::Phase::kFree && c.grasp_step == out[k].grasp_step) c.moved = moved;
  }
  return out;
}

std::string stepList(const std::vector<std::size_t>& steps) {
  std::string list;
  for (std::size_t i = 0; i < steps.size(); ++i)
    list += (i == 0 ? "" : i + 1 == steps.size() ? " and " : ", ") + std::to_string(steps[i] + 1);
  return (steps.size() == 1 ? "step " : "steps ") + list;
}

// kRelativeToCarried: the steps relative to the carried object and farther than
// motion_radius from where it was grasped: the release, and the carry before it and the
// retreat after it when the release moved the object. One warning per grasp, on its
// release when that is among them; its fix moves them all to one frame in one edit.
void warnRelativeToCarried(const Action& action, Arm arm, const ArmTrack& t, const std::vector<Carry>& carries,
                           const FrameWarningOptions& o, std::vector<FrameWarning>* out) {
  std::size_t k = 0;
  while (k < t.gripper.size()) {
    std::vector<std::size_t> wrong;
    std::optional<std::size_t> release;
    const std::size_t grasp = carries[k].grasp_step;
    for (; k < t.gripper.size() && carries[k].phase != Carry::Phase::kFree && carries[k].grasp_step == grasp; ++k) {
      const Carry& c = carries[k];
      if (!t.position[k] || t.frame[k] != c.object || !c.moved) continue;
      if ((*t.position[k] - c.grasp_position).norm() <= o.motion_radius) continue;
      wrong.push_back(k);
      if (c.phase == Carry::Phase::kReleasing) release = k;
    }
    if (wrong.empty()) {
      ++k;
      continue;
    }
    const std::size_t shown = release ? *release : wrong.front();
    const Carry& c = carries[shown];
    FrameWarning w = makeWarning(
        shown, arm, FrameWarningKind::kRelativeToCarried,
        std::string(release ? "the place (" : "the carry (") + stepList(wrong) + ") is relative to " + c.object +
            ", the object this gripper carries from step " + std::to_string(c.grasp_step + 1) + ": it moves with where " +
            c.object + " started (" + centimetres((*t.position[shown] - c.grasp_position).norm()) +
            " from where it was grasped).",
        nearestFrame(action, *t.position[shown], o.d_max, c.object));
    w.fix.kind = EditRequest::Kind::kChangeReferenceFrames;
    w.fix.steps = wrong;
    out->push_back(std::move(w));
  }
}

// kFarFromFrame: relative to a landmark farther than d_max.
// The fix never proposes the object the arm carries (the mistake kRelativeToCarried names).
void warnFarFromFrame(const Action& action, Arm arm, const ArmTrack& t, const std::vector<Carry>& carries,
                      const FrameWarningOptions& o, std::vector<FrameWarning>* out) {
  for (std::size_t k = 0; k < t.gripper.size(); ++k) {
    if (!t.position[k] || isBase(t.frame[k])) continue;
    const double d = distanceToLandmark(action, *t.position[k], t.frame[k]);
    if (d <= o.d_max) continue;
    out->push_back(makeWarning(k, arm, FrameWarningKind::kFarFromFrame,
                               "relative to " + t.frame[k] + ", " + centimetres(d) +
                                   " from the gripper (farther than d_max = " + centimetres(o.d_max) +
                                   "): an edit chose this frame, the demonstration would not.",
                               nearestFrame(action, *t.position[k], o.d_max, carries[k].object)));
  }
}

// kSplitMotion: a grasp or release and its approach or retreat (within motion_radius)
// relative to two different objects; the one nearer the grasp or release is suggested.
void warnSplitMotion(const Action& action, Arm arm, const ArmTrack& t, const FrameWarningOptions& o,
                     std::vector<FrameWarning>* out) {
  const std::size_t n = t.gripper.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (!(isGrasp(t, k) || isRelease(t, k)) || !t.position[k] || isBase(t.frame[k])) continue;
    const std::string what = isGrasp(t, k) ? "grasp" : "release";
    for (const std::size_t j : {k - 1, k + 1}) {
      if (j >= n || !t.position[j] || isBase(t.frame[j]) || t.frame[j] == t.frame[k]) continue;
      const double apart = (*t.position[j] - *t.position[k]).norm();
      if (apart > o.motion_radius) continue;
      const bool keep_k = distanceToLandmark(action, *t.position[k], t.frame[k]) <=
                          distanceToLandmark(action, *t.position[k], t.frame[j]);
      const std::size_t wrong = keep_k ? j : k, right = keep_k ? k : j;
      const std::string role = j < k ? "approach" : "retreat";
      const std::string sentence =
          wrong == k ? "the " + what + " is relative to " + t.frame[k] + " but its " + role + " (step " +
                           std::to_string(j + 1) + ") is relative to " + t.frame[j]
                     : "the " + role + (j < k ? " to the " : " from the ") + what + " in step " +
                           std::to_string(k + 1) + " is relative to " + t.frame[j] + " but the " + what +
                           " is relative to " + t.frame[k];
      out->push_back(makeWarning(
          wrong, arm, FrameWarningKind::kSplitMotion,
          sentence + ", " + centimetres(apart) + " apart in one motion: probably both are meant relative to " +
              t.frame[right] + ".",
          t.frame[right]));
    }
  }
}

// kAbsoluteNearObject: an absolute grasp with a landmark within d_max.
void warnAbsoluteNearObject(const Action& action, Arm arm, const ArmTrack& t, const FrameWarningOptions& o,
                            std::vector<FrameWarning>* out) {
  for (std::size_t k = 0; k < t.gripper.size(); ++k) {
    if (!isGrasp(t, k) || !t.position[k] || !isBase(t.frame[k])) continue;
    const std::string near = nearestFrame(action, *t.position[k], o.d_max);
    if (isBase(near)) continue;
    out->push_back(makeWarning(k, arm, FrameWarningKind::kAbsoluteNearObject,
                               "the grasp is absolute although " + near + " was " +
                                   centimetres(distanceToLandmark(action, *t.position[k], near)) +
                                   " from the gripper: wherever " + near + " starts, the grasp stays put.",
                               near));
  }
}

}  // namespace

bool FrameWarningOptions::IsValid(std::string* error) const {
  if (!std::isfinite(d_max) || d_max < 0.0)
    return optionInvalid(error, "d_max must be a finite distance >= 0 m (got " + std::to_string(d_max) + ")");
  if (!std::isfinite(motion_radius) || motion_radius <= 0.0)
    return optionInvalid(error,
                         "motion_radius must be a finite distance > 0 m (got " + std::to_string(motion_radius) + ")");
  return true;
}

const char* toString(FrameWarningKind kind) {
  switch (kind) {
    case FrameWarningKind::kRelativeToCarried: return "relative_to_carried";
    case FrameWarningKind::kFarFromFrame: return "far_from_frame";
    case FrameWarningKind::kSplitMotion: return "split_motion";
    case FrameWarningKind::kAbsoluteNearObject: return "absolute_near_object";
  }
  return "unknown";
}

std::vector<FrameWarning> frameWarnings(const Action& action, const FrameWarningOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("frame warning options: " + why);
  std::vector<FrameWarning> all;
  for (const Arm arm : kArms) {
    const ArmTrack t = trackOf(action, arm);
    const std::vector<Carry> carries = carriesOf(action, t, options);
    warnRelativeToCarried(action, arm, t, carries, options, &all);
    warnFarFromFrame(action, arm, t, carries, options, &all);
    warnSplitMotion(action, arm, t, options, &all);
    warnAbsoluteNearObject(action, arm, t, options, &all);
  }
  // One arm state, one suggestion: a warning is dropped when one kept before it (of an
  // earlier kind, the more specific) already changes that arm state's frame.
  std::stable_sort(all.begin(), all.end(), [](const FrameWarning& a, const FrameWarning& b) { return a.kind < b.kind; });
  const auto fixes = [](const FrameWarning& x, std::size_t step, Arm arm) {
    if (x.arm != arm) return false;
    if (x.fix.kind == EditRequest::Kind::kChangeReferenceFrames)
      return std::find(x.fix.steps.begin(), x.fix.steps.end(), step) != x.fix.steps.end();
    return x.fix.step == step;
  };
  std::vector<FrameWarning> out;
  for (auto& w : all) {
    const bool said =
        std::any_of(out.begin(), out.end(), [&](const FrameWarning& x) { return fixes(x, w.step, w.arm); });
    if (!said) out.push_back(std::move(w));
  }
  const auto key = [](const FrameWarning& w) { return std::make_tuple(w.step, static_cast<int>(w.arm), w.kind); };
  std::stable_sort(out.begin(), out.end(), [&](const FrameWarning& a, const FrameWarning& b) { return key(a) < key(b); });
  return out;
}

}  // namespace pbd
