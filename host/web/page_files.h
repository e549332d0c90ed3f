// The pages' files (host/web/page/), compiled in by embed_page.cmake: name -> contents.
#pragma once

#include <map>
#include <string>

namespace goniocal::web {
const std::map<std::string, std::string>& page_files();
}
