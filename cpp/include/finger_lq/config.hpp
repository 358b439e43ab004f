#pragma once
//! Compile-once switch (as Pinocchio's ENABLE_TEMPLATE_INSTANTIATION and Crocoddyl's extern templates).
//!
//! The engine is header-first: every template works from the headers alone, for any size. The compiled
//! library `finger_lq::finger_lq` also holds explicit instantiations of the engine for the paper's finger
//! (n = 3; contact on a line, m = 1, and with the fingertip pinned, m = 2) and for run-time sizes
//! (Dynamic). Its CMake target defines FINGER_LQ_EXTERN_TEMPLATES=1 for everything that links it, so those sizes are
//! declared `extern template` in the headers and compiled once, in the library, instead of in every file that includes
//! them. Other sizes (n = 5, ...) are instantiated where they are used, as before.
//!
//! Turn it off for one file with FINGER_LQ_HEADER_ONLY (the benchmarks do, so that they instantiate the
//! engine with their own -march=native flags). The library's instantiation files turn it off with
//! FINGER_LQ_INSTANTIATING, so that the code they compile is inlined exactly as in a header-only build.
//! A file compiled with EIGEN_RUNTIME_NO_MALLOC is header-only too: the library's copies are compiled
//! without Eigen's allocation check, so a check made through them could not fail. (The project's own
//! allocation tests count malloc itself instead, in the library's code: cpp/tests/support.)
//!
//! The class templates' longer member functions are defined below their classes, not inside them:
//! an in-class definition is inline, and `extern template` does not keep a translation unit from
//! instantiating inline members (it compiled them again in every file that called them).
#if defined(FINGER_LQ_HEADER_ONLY) || defined(FINGER_LQ_INSTANTIATING) || defined(EIGEN_RUNTIME_NO_MALLOC)
#undef FINGER_LQ_EXTERN_TEMPLATES
#define FINGER_LQ_EXTERN_TEMPLATES 0
#elif !defined(FINGER_LQ_EXTERN_TEMPLATES)
#define FINGER_LQ_EXTERN_TEMPLATES 0
#endif
