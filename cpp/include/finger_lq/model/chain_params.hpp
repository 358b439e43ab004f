#pragma once
//! Physical parameters of an n-link planar chain, with the paper's preset.
#include <string>
#include <vector>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Parameters of a planar serial chain of revolute joints. Link i rotates by theta_i
//! relative to link i-1; the absolute angle is phi_i = theta_1 + ... + theta_i.
//! All SI units. Sizes are run-time; `Chain<N>` checks them against N.
struct ChainParams {
  VecX lengths;  //!< link lengths l_i [m] (n), > 0
  VecX masses;   //!< link masses m_i [kg] (n), > 0
  VecX
      com_offsets;  //!< distance of link i's centre of mass from its proximal joint [m] (n), in [0, l_i]; the paper: l_i
  VecX inertias;    //!< rotational inertia of link i about its centre of mass [kg m^2] (n), >= 0; the paper: 0
  Vec2 gravity = Vec2::Zero();  //!< gravity acceleration in the plane [m/s^2]; the paper: zero (horizontal plane)

  int dof() const { return static_cast<int>(lengths.size()); }

  //! Point masses at the distal ends (the paper's model): com_offsets = lengths, inertias = 0.
  static ChainParams point_masses(const VecX& lengths, const VecX& masses, const Vec2& gravity = Vec2::Zero()) {
    ChainParams p;
    p.lengths = lengths;
    p.masses = masses;
    p.com_offsets = lengths;
    p.inertias = VecX::Zero(lengths.size());
    p.gravity = gravity;
    return p;
  }

  //! The paper's index finger (section IV; docs/reference_problem.md): l = (0.06, 0.06, 0.05) m,
  //! m = (0.05, 0.05, 0.03) kg as point masses at the distal ends, no gravity.
  static ChainParams paper() {
    return point_masses((VecX(3) << 0.06, 0.06, 0.05).finished(), (VecX(3) << 0.05, 0.05, 0.03).finished());
  }

  //! A uniform n-link chain for scaling studies: total length and mass split evenly, point masses.
  static ChainParams uniform(int n, Scalar total_length = 0.17, Scalar total_mass = 0.13);

  //! Throws InvalidArgument naming the field if a size, sign or value is wrong.
  void validate() const;
};

}  // namespace finger_lq
