// The JSON schemas of the Foxglove channels (foxglove_server.hpp): the files of
// server/foxglove/schemas, embedded at build time (server/foxglove/embed_schemas.cmake), each
// named by its schema name ("foxglove.Grid", ...; the file's "title").
#pragma once

#include <span>
#include <string_view>

namespace pss::foxglove {

struct EmbeddedSchema {
  std::string_view name;  // "foxglove.SceneUpdate"
  std::string_view text;  // the file as it is
};

std::span<const EmbeddedSchema> embedded_schemas();

}  // namespace pss::foxglove
