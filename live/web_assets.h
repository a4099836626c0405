#pragma once
// The live view's page (live/web/), compiled into the library at build time
// (cmake/embed_web.cmake writes web_assets.cpp from the files): the binary serves it without
// an installed copy of the sources.

#include <string>

namespace ipamacs::live {

struct WebAsset {
  const char* name;  ///< "index.html", "app.js", "style.css"
  const char* type;  ///< its Content-Type
  const char* text;
};

/// The asset of that name, or null.
const WebAsset* find_web_asset(const std::string& name);

}  // namespace ipamacs::live
