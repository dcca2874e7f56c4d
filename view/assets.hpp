#pragma once
/// The page's static files (view/page/), built into the binary by view/embed.cmake: the
/// server needs no files at run time and fetches nothing from elsewhere.

#include <string>
#include <vector>

namespace formation::view {

struct Asset {
  std::string path;  // URL path: "/", "/view.js", ...
  std::string mime;
  std::string content;
};

const std::vector<Asset>& assets();

}  // namespace formation::view
