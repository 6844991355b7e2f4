// lensmap module — finding and opening the modules (see loader.h).
#include "module/loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <system_error>

#include "core/text.h"

namespace lensmap::module {

namespace fs = std::filesystem;

std::vector<std::string> SearchFolders() {
  if (const char* dir = std::getenv("LENSMAP_MODULE_DIR"); dir && *dir) return {dir};
  std::vector<std::string> folders;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && exe.has_parent_path()) {
    folders.push_back(exe.parent_path().string());
    folders.push_back((exe.parent_path().parent_path() / "lib" / "lensmap").string());
  }
  folders.emplace_back(LENSMAP_MODULE_BUILD_DIR);
  return folders;
}

Expected<void*> LoadEntryPoint(const ModuleInfo& info, const std::string& needed_by) {
  static std::mutex mutex;
  static std::map<std::string, void*> loaded;  // file -> entry point
  const std::lock_guard<std::mutex> lock(mutex);
  if (auto it = loaded.find(info.file); it != loaded.end()) return it->second;

  const std::vector<std::string> folders = SearchFolders();
  std::string attempts;
  for (const std::string& folder : folders) {
    const std::string path = (fs::path(folder) / info.file).string();
    // RTLD_LOCAL: the module's symbols (and its dependencies') stay out of the global scope.
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    void* entry = handle ? ::dlsym(handle, info.entry) : nullptr;
    if (entry) {
      loaded[info.file] = entry;
      return entry;
    }
    const char* e = ::dlerror();
    attempts += "; ";
    attempts += e ? e : path + ": no entry point " + info.entry;
  }
  std::string searched;
  for (const std::string& folder : folders) {
    if (!searched.empty()) searched += ", ";
    searched += Quote(folder);
  }
  const char* env = std::getenv("LENSMAP_MODULE_DIR");
  return Error{needed_by + "the module " + info.file + " (" + info.description +
               ") cannot be loaded; searched " + searched +
               (env && *env ? " (LENSMAP_MODULE_DIR)" : "") + attempts};
}

}  // namespace lensmap::module
