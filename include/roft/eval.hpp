// roft/eval.hpp — umbrella for roft's evaluation: epipolar geometry of feature tracks, ground-truth
// interpolation, and trajectory evaluation as evo defines it (association, Umeyama alignment,
// ATE, RPE, trajectory files, PNG plots). See docs/evaluation.md.
#pragma once

#include "roft/eval/alignment.hpp"
#include "roft/eval/association.hpp"
#include "roft/eval/ate.hpp"
#include "roft/eval/epipolar.hpp"
#include "roft/eval/evaluate.hpp"
#include "roft/eval/interpolate_pose.hpp"
#include "roft/eval/plot.hpp"
#include "roft/eval/rpe.hpp"
#include "roft/eval/statistics.hpp"
#include "roft/eval/trajectory_file.hpp"
