// wbc/allocation_counter.hpp: the allocation counters that qp_solver_test.cpp installs for the whole test_wbc.
#pragma once

// global operator new calls, and malloc calls (counted only when wbc_test_counts_malloc(): not under sanitizers)
long wbc_test_new_calls();
long wbc_test_malloc_calls();
bool wbc_test_counts_malloc();
