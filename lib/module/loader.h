// lensmap module — loading the optional parts of lensmap (shared libraries opened with dlopen
// on first use), so that a process pays for a heavy dependency only when it uses it:
// liblensmap_oiio.so (OpenImageIO: every image format other than EXR) and liblensmap_embree.so
// (Embree: the ray-traced reference).
//
// A module is a self-contained shared library with one extern "C" entry point that takes the
// interface version lensmap was built with and returns the module's interface object (nullptr
// when the versions differ). It links none of lensmap_lib, so it holds no second copy of its
// state; only plain types (std::string, std::vector, io::Image, Expected) and the interface's
// virtual calls cross the boundary.
//
// Where a module is looked for, in order:
// - LENSMAP_MODULE_DIR, when that environment variable is set (and not empty): that folder only;
// - the running executable's folder (/proc/self/exe), then <that folder>/../lib/lensmap (an
//   installed tree: bin/lensmap, lib/lensmap/*.so);
// - the build folder the modules were built in (compiled in), for the tests and benchmarks.
// A loaded module stays loaded until the process ends.
#pragma once

#include <string>
#include <vector>

#include "core/expected.h"

namespace lensmap::module {

// What a module is: its file, what it brings, and its entry point.
struct ModuleInfo {
  const char* file;         // "liblensmap_oiio.so"
  const char* description;  // "OpenImageIO, for image formats other than EXR"
  const char* entry;        // "lensmap_oiio_module"
};

// The folders searched for modules, in order (see the top of this file).
std::vector<std::string> SearchFolders();

// Opens `info.file` from the first folder that holds one (once per process; later calls
// return the same entry point) and returns its entry point. Error (the message starts with
// `needed_by`, e.g. "cannot write 'a.png': "): which module, the folders searched, and
// dlerror() of every attempt.
Expected<void*> LoadEntryPoint(const ModuleInfo& info, const std::string& needed_by);

}  // namespace lensmap::module
