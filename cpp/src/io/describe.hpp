#pragma once
//! A human-readable description of a finger at a posture (the CLI's `--describe`).
#include <ostream>
#include <string>

#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain_params.hpp"

namespace finger_lq::io {

//! Loads the `model` section of a task file: `preset` (paper | uniform) and optional
//! `lengths`, `masses`, `com_offsets`, `inertias`, `gravity` overrides, and `theta0_deg`.
//! Throws InvalidArgument naming the key on bad input.
struct ModelSection {
  ChainParams params = ChainParams::paper();
  VecX theta0_deg;  //!< posture to describe [deg] (n)
};
ModelSection load_model_section(const std::string& path);

//! Prints fingertip position, J and M of the chain at theta [rad].
void describe_posture(std::ostream& os, const ChainParams& params, const VecX& theta);

}  // namespace finger_lq::io
