#pragma once
// The CLI's own checks and hints, so that a mistake reads as plainly as a file error does:
//  - numeric validators whose messages say what was expected, and that a unit goes in the
//    option's name, not in its value:
//      --duration: '5s' is not a number (give the number alone, in the unit --help states: 5)
//      --freq: 20000 is outside 1 … 10000
//  - "did you mean" for a mistyped subcommand or option, from the command line and the
//    command tree (did_you_mean(); main() prints it after CLI11's message):
//      ipamacs simulte move   →  did you mean 'simulate'?
//      ipamacs run p.txt --freqq 50  →  did you mean --freq?
//  - axis names in either case (--axis X is --axis x).
#include <CLI/CLI.hpp>
#include <string>

namespace ipamacs::app {

/// A number > 0.
CLI::Validator positive_number();
/// A number ≥ 0.
CLI::Validator non_negative_number();
/// A number in [lo, hi].
CLI::Validator in_range(double lo, double hi);
/// x, y or z in either case, given to the option in lower case.
CLI::Validator axis_name();

/// "did you mean 'simulate'?" / "did you mean --freq?" for the first word of argv that is
/// neither a subcommand nor an option of the command it follows and is close to one (edit
/// distance ≤ max(1, length/3)); "" when there is none.
std::string did_you_mean(const CLI::App& app, int argc, const char* const* argv);

}  // namespace ipamacs::app
