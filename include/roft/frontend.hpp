// roft/frontend.hpp — umbrella header of the feature tracking front end.
#pragma once

#include "roft/flow/anchored_refinement.hpp"
#include "roft/flow/flow_policy.hpp"
#include "roft/flow/klt_flow.hpp"
#include "roft/flow/photometric_refinement.hpp"
#include "roft/flow/raft_flow.hpp"
#include "roft/frontend/detector.hpp"
#include "roft/frontend/draw_tracks.hpp"
#include "roft/frontend/feature_frame.hpp"
#include "roft/frontend/feature_tracker.hpp"
#include "roft/frontend/fundamental_ransac_rejector.hpp"
#include "roft/frontend/kdtree_motion_rejector.hpp"
#include "roft/frontend/rejector.hpp"
