// lensmap — writing a command's output files: one transaction, never over an input.
//
// Every destination is looked at with stat (symlinks followed) when the transaction commits:
// - absent, or a regular file: the data goes to a temporary file beside it (beside a symlink's
//   target), renamed over it once every output of the transaction is complete, so a reader
//   never sees a partial file; the mode of a replaced file is kept;
// - a character or block device or a FIFO (/dev/stdout in a pipeline, /dev/null): written in
//   place, with every write checked (/dev/full fails), once every temporary is complete and
//   before any rename; an output made by a FileWriter is first written to a temporary file in
//   the system's temporary folder, then its bytes are copied to the device;
// - a folder (or a socket): refused.
// On any failure the temporaries are removed and no destination is renamed over: nothing is
// left behind (only bytes already sent to a device cannot be taken back).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"

namespace lensmap::io {

// Writes a complete file at `path` (a temporary the transaction chose); an error names the
// destination, not the temporary.
using FileWriter = std::function<Status(const std::string& path)>;

class OutputTransaction {
 public:
  // An output holding `bytes`.
  void AddBytes(std::filesystem::path destination, std::string bytes);
  // An output made by `writer`. What it refers to must live until Commit returns.
  void AddFile(std::filesystem::path destination, FileWriter writer);
  // The destinations, in the order added.
  std::vector<std::filesystem::path> Destinations() const;
  // Writes every output as described above. Errors name the destination: a folder; two
  // outputs that are the same file; a missing folder; any write, close or rename failure. The
  // transaction is empty afterwards.
  Status Commit();

 private:
  struct Entry {
    std::filesystem::path destination;
    std::string bytes;
    FileWriter writer;  // empty for bytes
  };
  std::vector<Entry> entries_;
};

// Checks a command's outputs before it does any work: Error when an output is a folder, when
// its folder does not exist, when two outputs are the same file, or when an output is one of
// `inputs` (the same file by identity, st_dev and st_ino with symlinks followed, not by name;
// devices are exempt: `-o /dev/stdout` with an input read from /dev/stdin is fine). Inputs that
// do not exist are ignored.
Status CheckOutputs(const std::vector<std::filesystem::path>& outputs,
                    const std::vector<std::filesystem::path>& inputs);

// A transaction of one output holding `bytes`.
Status WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace lensmap::io
