// accelid/formats/estimate_file.hpp: an estimate table read from a file in any of its formats
// (estimate_table.hpp), with the columns of a binary file named or found.
#pragma once

#include <functional>
#include <string>

#include "accelid/formats/estimate_table.hpp"

namespace accelid {

/// The estimate table of `path` ('-' = stdin) in `format`. A binary file's columns are `columns`: a method name
/// (its layout, named_estimate_layout) or NAME,NAME,...; a .npy without `columns` has the layout whose column
/// count is the file's, when exactly one has it. std::invalid_argument (naming --columns) when the columns
/// cannot be told; `stop` ends the reading early (InputFile).
EstimateTable read_estimate_file(const std::string& path, TableFormat format, const std::string& columns,
                                 const std::function<bool()>& stop = {});

}  // namespace accelid
