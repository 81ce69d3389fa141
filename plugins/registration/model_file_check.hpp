// Structural checks of model files before a third-party reader sees them.
// PCL's and VTK's readers trust the header: a count larger than the data
// crashes them (VTK POLYGONS, a PCD holding text), hangs them (a PLY claiming
// 2e9 vertices) or "reads" made-up vertices with exit 0. Each check walks the
// header and the counts against the bytes actually present, and throws
// mspipe::DataError naming the file, the line where there is one, and what is
// wrong.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace mspipe::registration {

/// What a checked file declares, for comparing with what the reader returns.
struct ModelFileCounts {
  std::size_t vertices = 0;  ///< points of the file (PLY vertex, PCD points, VTK POINTS, OBJ v, STL 3 x facets)
  std::size_t faces = 0;     ///< PLY face rows, VTK POLYGONS cells, OBJ f statements, STL facets
};

/// Checks a PLY, PCD, OBJ, STL or legacy VTK file (by extension). Throws mspipe::DataError.
ModelFileCounts check_model_file(const std::filesystem::path& path);

/// `text` with control and non-ASCII bytes as \xNN, cut to `max` characters: a
/// binary file's bytes are never echoed raw into a message.
std::string printable(const std::string& text, std::size_t max = 40);

}  // namespace mspipe::registration
