#include "accelid/formats/temporaries.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/types.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <utility>

namespace accelid {
namespace {

constexpr int kSlots = 64;  // a command has a handful of outputs at a time
constexpr std::size_t kPathBytes = 4096;

enum SlotState : int { kFree = 0, kFilling = 1, kFile = 2, kFolder = 3 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[kPathBytes] = {};
};
static_assert(std::atomic<int>::is_always_lock_free);

Slot g_slots[kSlots];

bool is_dot(const char* name) noexcept {
  return name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'));
}

/// Empties and removes a flat folder with system calls only (async-signal-safe). Entries are unlinked while
/// the folder is read, which may skip some: the folder is read again until a pass removes nothing.
void remove_folder_now(const char* path) noexcept {
  const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    alignas(alignof(dirent64)) char buffer[4096];
    for (int pass = 0; pass < 8; ++pass) {
      bool removed = false;
      ::lseek(fd, 0, SEEK_SET);
      for (;;) {
        const ssize_t n = ::getdents64(fd, buffer, sizeof buffer);
        if (n <= 0) break;
        for (ssize_t at = 0; at < n;) {
          const auto* entry = reinterpret_cast<const dirent64*>(buffer + at);
          at += entry->d_reclen;
          if (!is_dot(entry->d_name) && ::unlinkat(fd, entry->d_name, 0) == 0) removed = true;
        }
      }
      if (!removed) break;
    }
    ::close(fd);
  }
  ::rmdir(path);
}

}  // namespace

Temporary::Temporary(const std::string& path, bool folder) noexcept {
  if (path.size() >= kPathBytes) return;
  for (int k = 0; k < kSlots; ++k) {
    int expected = kFree;
    if (!g_slots[k].state.compare_exchange_strong(expected, kFilling)) continue;
    std::memcpy(g_slots[k].path, path.c_str(), path.size() + 1);
    g_slots[k].state.store(folder ? kFolder : kFile);
    slot_ = k;
    return;
  }
}

Temporary Temporary::make(std::string& pattern, bool folder, int& fd) noexcept {
  Temporary out;
  fd = -1;
  int slot = -1;
  if (pattern.size() < kPathBytes) {
    for (int k = 0; k < kSlots && slot < 0; ++k) {
      int expected = kFree;
      if (g_slots[k].state.compare_exchange_strong(expected, kFilling)) slot = k;
    }
  }
  if (slot < 0) {  // no slot: made unregistered
    if (folder)
      fd = ::mkdtemp(pattern.data()) != nullptr ? 0 : -1;
    else
      fd = ::mkstemp(pattern.data());
    return out;
  }
  // mkstemp/mkdtemp write the whole name before creating the file: the handler, seeing the slot active,
  // unlinks the template (nothing), or the name (the file, or nothing yet).
  Slot& s = g_slots[slot];
  std::memcpy(s.path, pattern.c_str(), pattern.size() + 1);
  s.state.store(folder ? kFolder : kFile);
  out.slot_ = slot;
  if (folder)
    fd = ::mkdtemp(s.path) != nullptr ? 0 : -1;
  else
    fd = ::mkstemp(s.path);
  const int error = errno;
  std::memcpy(pattern.data(), s.path, pattern.size());
  if (fd < 0) out.release();
  errno = error;
  return out;
}

Temporary Temporary::make_file(std::string& pattern, int& fd) noexcept { return make(pattern, false, fd); }

Temporary Temporary::make_folder(std::string& pattern, bool& made) noexcept {
  int result = -1;
  Temporary out = make(pattern, true, result);
  made = result == 0;
  return out;
}

Temporary::Temporary(Temporary&& other) noexcept : slot_(std::exchange(other.slot_, -1)) {}

Temporary& Temporary::operator=(Temporary&& other) noexcept {
  if (this != &other) {
    release();
    slot_ = std::exchange(other.slot_, -1);
  }
  return *this;
}

void Temporary::release() noexcept {
  if (slot_ >= 0) g_slots[slot_].state.store(kFree);
  slot_ = -1;
}

void remove_temporaries_now() noexcept {
  for (Slot& slot : g_slots) {
    const int state = slot.state.load();
    if (state == kFile) ::unlink(slot.path);
    if (state == kFolder) remove_folder_now(slot.path);
  }
}

}  // namespace accelid
