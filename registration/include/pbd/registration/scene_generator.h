// pbd/registration/scene_generator.h -- seeded synthetic registration scenes with ground truth.
//
// A scene is the landmarks an action recorded at demonstration (L_a) and the landmarks
// perceived at execution (L_e), with the true partner of each action landmark. It models
// what happens between the two on a tabletop (the paper's Sec. IV setting), not a rigid
// shift of the whole scene: objects are put back roughly where they were (a few cm off,
// turned), one may have been moved far, perception measures box sizes with noise,
// identical objects occur (three cups, two sponges), and unrelated objects (distractors,
// some of them the size of an action object) are on the table too.
//
// Used by `pbd bench registration` and by tests; deterministic for a given seed.
#pragma once

#include <cstdint>
#include <vector>

#include "pbd/core/landmark.h"
#include "pbd/registration/registration.h"

namespace pbd::registration {

struct SceneOptions {
  // Number of action landmarks (objects, plus markers below). >= 1.
  int action_landmarks = 6;
  // Objects seen at execution that are not in the action. >= 0.
  int distractors = 5;
  // Look-alikes: when true, 1-2 groups of 2-3 action objects share one true size, and
  // each distractor has probability lookalike_distractor_probability of copying an
  // action object's size.
  bool lookalikes = false;
  double lookalike_distractor_probability = 0.3;
  // Fiducial markers among the action landmarks (each with a unique id), at most
  // action_landmarks - 1. Default 0.
  int markers = 0;
  // Perception's size noise: each measured box extent gets N(0, sigma) at demonstration
  // and again at execution. Default 0.005 m.
  double size_noise = 0.005;
  // Objects are put back with an xy offset N(0, sigma) per axis (a few cm). Default 0.015 m.
  double placement_noise = 0.015;
  // Probability that a box seen at execution reports width and length swapped (turned
  // by about 90 degrees). Default 0.25.
  double turned_probability = 0.25;
  // Probability that one action object was moved far (to a free spot >= 0.2 m away).
  // Default 0.3.
  double moved_far_probability = 0.3;
  // Not part of the expected scenes (the robot returns to the table as it stood), but a
  // stress case: the robot base stands elsewhere, so the whole seen scene is turned by a
  // random yaw in [-0.5, 0.5] rad and shifted up to 0.3 m in the base frame. Default false.
  bool robot_moved = false;
  // Objects are never closer than this (centre to centre) -- they are physical. Default 0.10 m.
  double min_spacing = 0.10;
  // Table area per object (m^2), so large scenes keep the density of small ones.
  // Default 0.045 (32 objects on about 1.2 x 1.2 m).
  double area_per_object = 0.045;
  // Every scene has one right answer in principle (default true): a draw where no
  // method could know the answer is rejected and drawn again (Scene::rejected_draws
  // counts them). The rule: the object that moved far is where no geometry predicts it,
  // so only its size identifies it; a draw is ill-posed when a distractor's true box is
  // within the size margin of the moved object's true box on every sorted edge. The
  // margin is distinct_size_margin_sigmas standard deviations of the difference of two
  // size measurements of one box (sqrt(2) * size_noise per edge), at least 1 mm (twins
  // without noise). Default 3 (21 mm with the default noise): inside it, the measured sizes would rank the two boxes wrongly
  // in a sizeable fraction of draws, whatever the matcher. With unique_answer false the
  // draw is kept and marked Scene::ambiguous.
  bool unique_answer = true;
  double distinct_size_margin_sigmas = 3.0;
};

struct Scene {
  std::vector<Landmark> action;  // L_a, names "cup 0", ...
  std::vector<Landmark> seen;    // L_e, shuffled, names "seen 0", ...
  // truth[i]: the index in `seen` of action landmark i's true partner.
  std::vector<int> truth;
  bool has_lookalikes = false;   // some action object has a same-size twin (action or distractor)
  bool has_moved_far = false;
  // The object that moved far has a distractor of its true size (within the size margin,
  // SceneOptions::unique_answer) on the table: nothing seen can tell which of the two is
  // the action's (when the distractor stands near the old spot, it is even the more
  // plausible one). Only when unique_answer is off; otherwise such draws are rejected.
  bool ambiguous = false;
  // Ill-posed draws rejected before this one (SceneOptions::unique_answer).
  int rejected_draws = 0;
};

Scene generateScene(const SceneOptions& options, std::uint64_t seed);

// Fraction of action landmarks paired with their true partner, and whether all were.
struct SceneScore {
  int correct = 0;
  int total = 0;
  bool all_correct() const { return correct == total; }
};
SceneScore scoreAssignment(const Scene& scene, const RegistrationResult& result);

}  // namespace pbd::registration
