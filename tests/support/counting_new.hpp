#pragma once
/// @file
/// Counts the allocations made through the global operator new, for the tests that check that a
/// loop allocates nothing. Linked only into those test binaries (counting_new.cpp replaces the
/// global operator new and delete there).

namespace safeform::test {

/// Starts counting from zero.
void start_counting_allocations();

/// Stops counting and returns the allocations made since start_counting_allocations().
long stop_counting_allocations();

}  // namespace safeform::test
