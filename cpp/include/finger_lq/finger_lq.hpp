#pragma once
//! Umbrella header for a C++ controller that embeds the engine: `#include <finger_lq/finger_lq.hpp>`.
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/version.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/chain_params.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/integrators.hpp"
#include "finger_lq/model/numdiff.hpp"
