// roft/raft.hpp — umbrella header of the CPU RAFT (include/roft/raft/).
#pragma once

#include "roft/raft/config.hpp"
#include "roft/raft/corr.hpp"
#include "roft/raft/corr_on_demand.hpp"
#include "roft/raft/forward_interpolate.hpp"
#include "roft/raft/model.hpp"
#include "roft/raft/padder.hpp"
#include "roft/raft/sparse_query.hpp"
#include "roft/raft/update.hpp"
#include "roft/raft/upsample.hpp"
#include "roft/raft/video.hpp"
#include "roft/raft/weights.hpp"
