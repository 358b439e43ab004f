#pragma once
//! `finger_lq --plot`: the figures are drawn by the Python package (matplotlib), run as a child
//! process on the output folder once the results are written: `python3 -m finger_lq plot DIR`.
#include <string>

namespace finger_lq::cli {

//! The interpreter: $FINGER_LQ_PYTHON if set; else the python3 beside this executable (a wheel
//! installs both into the same scripts folder); else python3 on PATH.
std::string plot_interpreter();

//! Runs `<interpreter> -m finger_lq plot <dir>` (plus --gif); returns "" on success, else one line
//! saying what failed. The child's stderr passes through.
std::string run_plot(const std::string& dir, bool gif, bool quiet);

}  // namespace finger_lq::cli
