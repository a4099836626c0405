#pragma once
// What a fuzz target asserts about a successful parse: a broken promise traps, which
// libFuzzer (and the replay tests) report as a finding with the input that caused it.

namespace ipamacs::fuzz {

inline void require(bool condition) {
  if (!condition) __builtin_trap();
}

}  // namespace ipamacs::fuzz
