#pragma once
// The error of a rig description file (model/rig_file.h, model/rig_table.h): what() starts
// with "file:line:column: " where the value has a location, else with the file's path.

#include <stdexcept>

namespace ipamacs::model {

/// An error in a rig file, with its location in what().
class RigFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ipamacs::model
