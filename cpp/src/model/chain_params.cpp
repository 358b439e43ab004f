// ChainParams' checks and the uniform chain, compiled once (every model, design and simulator file builds a
// chain from its parameters).
#include "finger_lq/model/chain_params.hpp"

#include <string>

namespace finger_lq {

void ChainParams::validate() const {
  const char* where = "ChainParams";
  const long n = lengths.size();
  detail::require(n >= 1, "ChainParams: lengths must have at least one entry, got 0", "lengths");
  detail::require_size(masses.size(), n, where, "masses");
  detail::require_size(com_offsets.size(), n, where, "com_offsets");
  detail::require_size(inertias.size(), n, where, "inertias");
  detail::require_finite(lengths, where, "lengths");
  detail::require_finite(masses, where, "masses");
  detail::require_finite(com_offsets, where, "com_offsets");
  detail::require_finite(inertias, where, "inertias");
  detail::require_finite(gravity, where, "gravity");
  for (long i = 0; i < n; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    detail::require(lengths[i] > 0, "ChainParams: lengths" + idx + " must be > 0, got " + detail::fmt(lengths[i]),
                    "lengths");
    detail::require(masses[i] > 0, "ChainParams: masses" + idx + " must be > 0, got " + detail::fmt(masses[i]),
                    "masses");
    detail::require(
        com_offsets[i] >= 0 && com_offsets[i] <= lengths[i],
        "ChainParams: com_offsets" + idx + " must lie in [0, lengths" + idx + "], got " + detail::fmt(com_offsets[i]),
        "com_offsets");
    detail::require(inertias[i] >= 0,
                    "ChainParams: inertias" + idx + " must be >= 0, got " + detail::fmt(inertias[i]), "inertias");
  }
}

ChainParams ChainParams::uniform(int n, Scalar total_length, Scalar total_mass) {
  detail::require(n >= 1, "ChainParams::uniform: n must be >= 1, got " + std::to_string(n));
  return point_masses(VecX::Constant(n, total_length / n), VecX::Constant(n, total_mass / n));
}

}  // namespace finger_lq
