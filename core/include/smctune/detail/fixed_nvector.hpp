#pragma once
// The fixed-length vector operations of the plant's ARKStep vectors (core/src/plant.cpp), exposed
// for tests/test_simulate.cpp, which checks them bit for bit against SUNDIALS' serial ones.
struct _generic_N_Vector;  // SUNDIALS' N_Vector is a pointer to it

namespace smctune::detail {

/// Replaces N_VLinearSum, N_VScale, N_VConst, N_VWrmsNorm and N_VLinearCombination of a serial
/// N_Vector of length 12 or 18 (and of every later clone of it) by versions for that length: the same
/// special cases and the same arithmetic in the same order as SUNDIALS 6.4.1's serial vector with
/// its default operations (fused operations off), so the same bits, in fewer instructions. Throws std::logic_error for another length.
void use_fixed_length_ops(_generic_N_Vector* v);
/// The same operations for a vector of any length (the length read at each call): the plant's
/// state augmented by its tangent (docs/GRADIENTS.md).
void use_any_length_ops(_generic_N_Vector* v);

}  // namespace smctune::detail
