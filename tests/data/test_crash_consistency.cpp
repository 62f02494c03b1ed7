#include <gtest/gtest.h>

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include <sqlite3.h>

#include "data_test_util.hpp"
#include "pickahead/data/dataset.hpp"

namespace pickahead {
namespace {

using test::DataTest;
using test::make_bin_image;
using test::make_episode_info;
using test::make_record;

class CrashConsistency : public DataTest {};
class CrashConsistencyAnyEngine : public test::AnyEngine {};
INSTANTIATE_TEST_SUITE_P(Engines, CrashConsistencyAnyEngine, test::engine_values(), test::engine_name);

// The child: records actions as fast as it can until it is killed. It opens its own connection (SQLite
// connections must not cross fork) and never returns into GoogleTest.
// `images`: a few distinct images, made before fork so that the child starts writing at once.
// `committed_fd` (optional): once record_action has returned for the `signal_after`-th time, one byte
// is written there (the action is committed), and the child goes on recording.
[[noreturn]] void record_until_killed(const std::string& file, const std::vector<OrthographicImage>& images,
                                      int committed_fd = -1, int signal_after = 0) {
  try {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    const std::int64_t episode = dataset.begin_episode(make_episode_info());
    std::int64_t previous_after = 0;
    for (int step = 0;; ++step) {
      const OrthographicImage& after = images[static_cast<std::size_t>(step) % images.size()];
      ActionRecord record = make_record(episode, step, primitive_from_index(step % primitive_count), step % 2);
      const RecordedIds ids = step == 0 ? dataset.record_action(record, images.back(), after)
                                        : dataset.record_action(record, previous_after, after);
      previous_after = ids.image_after_id;
      if (committed_fd >= 0 && step + 1 == signal_after && write(committed_fd, "c", 1) != 1) break;
    }
  } catch (...) {
  }
  _exit(3);  // only reached on an error: the parent sees an exit instead of SIGKILL
}

// Blocks until the child writes its byte to `fd`; false when it ended (closed its end) before.
bool wait_for_signal(int fd) {
  char byte = 0;
  for (;;) {
    const ssize_t n = read(fd, &byte, 1);
    if (n == 1) return true;
    if (n == 0 || errno != EINTR) return false;
  }
}

// Waits for the child and fails unless SIGKILL ended it (any other end means it failed to record).
void expect_killed(pid_t child) {
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "the child stopped by itself (status " << status << "): it failed to record";
}

// Reopens the file after a kill (which recovers the WAL) and checks what a torn record_action would
// break. Returns the number of actions.
std::vector<OrthographicImage> distinct_images() {
  std::vector<OrthographicImage> images;
  for (std::uint32_t k = 0; k < 4; ++k) images.push_back(make_bin_image(k));
  return images;
}

std::int64_t check_consistent(const std::string& file) {
  // A reader sees the crashed file as it is (the WAL still there) ...
  const std::int64_t seen_read_only = Dataset::open(file, OpenMode::read_only).action_count();
  // ... and so does a writer, which recovers the WAL on opening.
  Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
  EXPECT_EQ(dataset.integrity_check(), "ok");
  const std::vector<ActionRecord> actions = dataset.actions();
  EXPECT_EQ(static_cast<std::int64_t>(actions.size()), seen_read_only);
  std::set<std::int64_t> referenced;
  std::map<std::int64_t, int> next_step;  // per episode: steps must be 0, 1, 2, ... without gaps
  for (const ActionRecord& action : actions) {
    EXPECT_EQ(action.step, next_step[action.episode_id]++) << "action " << action.id;
    for (const std::int64_t id : {action.image_before_id, action.image_after_id}) {
      if (!referenced.insert(id).second) continue;
      try {
        const OrthographicImage image = dataset.load_image(id);
        EXPECT_EQ(image.width(), test::bin_image_width);
        EXPECT_EQ(image.height(), test::bin_image_height);
      } catch (const std::exception& error) {
        ADD_FAILURE() << "action " << action.id << ": " << error.what();
      }
    }
  }
  // Every image belongs to an action: one before image per episode, then one after image per action.
  // An image without its action would mean a record_action was torn apart.
  EXPECT_EQ(dataset.stats().images, static_cast<std::int64_t>(actions.size() + next_step.size()));
  return static_cast<std::int64_t>(actions.size());
}

TEST_P(CrashConsistencyAnyEngine, KilledWriterNeverLeavesAnActionWithoutItsImages) {
  const std::string file = location("crash");
  { Dataset::open(file, OpenMode::create_or_open); }  // the schema exists before the first child starts
  const std::vector<OrthographicImage> images = distinct_images();

  std::int64_t previous_actions = 0;
  constexpr int rounds = 3;
  for (int round = 0; round < rounds; ++round) {
    // The kill follows the child's k-th committed action (k = 1, 4, 7): it lands wherever the child is
    // in the action after, whatever the machine's speed.
    const int committed_before_kill = 1 + 3 * round;
    int committed[2];
    ASSERT_EQ(pipe(committed), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0) << "fork failed";
    if (child == 0) {
      close(committed[0]);
      record_until_killed(file, images, committed[1], committed_before_kill);
    }
    close(committed[1]);
    const bool signalled = wait_for_signal(committed[0]);
    close(committed[0]);
    ASSERT_EQ(kill(child, SIGKILL), 0);
    expect_killed(child);
    ASSERT_TRUE(signalled) << "round " << round << ": the child ended before its " << committed_before_kill
                           << "-th action";
    const std::int64_t actions = check_consistent(file);
    EXPECT_GE(actions, previous_actions + committed_before_kill)
        << "round " << round << ": an action the child had committed is gone";
    previous_actions = actions;
  }
  const DatasetStats stats = Dataset::open(file, OpenMode::read_only).stats();
  EXPECT_EQ(stats.episodes, rounds);
  std::printf("[          ] %lld actions recorded in %d killed runs\n", static_cast<long long>(stats.actions), rounds);
}

// Writers on several machines, each with its own episodes, and a reader (the trainer) at the same time.
[[noreturn]] void record_episode(const std::string& location, int actions, std::uint32_t image_seed) {
  try {
    Dataset dataset = Dataset::open(location, OpenMode::create_or_open);
    const std::int64_t episode = dataset.begin_episode(make_episode_info());
    std::int64_t previous = dataset.store_image(make_bin_image(image_seed));
    for (int step = 0; step < actions; ++step) {
      const ActionRecord record = make_record(episode, step, primitive_from_index(step % primitive_count), step % 2);
      previous = dataset.record_action(record, previous, make_bin_image(image_seed + 1 + step)).image_after_id;
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "writer: %s\n", error.what());
    _exit(3);
  }
  _exit(0);
}

TEST_P(CrashConsistencyAnyEngine, ConcurrentWritersKeepTheirEpisodesAndAReaderSeesOnlyWholeActions) {
  const std::string where = location("concurrent");
  { Dataset::open(where, OpenMode::create_or_open); }
  constexpr int writers = 3;
  constexpr int actions_each = 25;
  std::vector<pid_t> children;
  for (int k = 0; k < writers; ++k) {
    const pid_t child = fork();
    ASSERT_GE(child, 0) << "fork failed";
    if (child == 0) record_episode(where, actions_each, static_cast<std::uint32_t>(1000 * (k + 1)));
    children.push_back(child);
  }
  // Read while they write: every action seen has its images, and the count never goes back.
  const Dataset reader = Dataset::open(where, OpenMode::read_only);
  std::int64_t seen = 0;
  int reads = 0;
  while (seen < writers * actions_each && reads < 2000) {
    const std::vector<ActionRecord> actions = reader.actions();
    EXPECT_GE(static_cast<std::int64_t>(actions.size()), seen);
    seen = static_cast<std::int64_t>(actions.size());
    if (!actions.empty()) {
      EXPECT_NO_THROW(reader.load_image(actions.back().image_after_id));
    }
    ++reads;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (const pid_t child : children) {
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a writer failed (status " << status << ")";
  }
  EXPECT_EQ(check_consistent(where), writers * actions_each);
  const Dataset dataset = Dataset::open(where, OpenMode::read_only);
  EXPECT_EQ(dataset.episodes().size(), static_cast<std::size_t>(writers));
  for (const Episode& episode : dataset.episodes()) {
    EXPECT_EQ(dataset.actions({.episode_id = episode.id}).size(), static_cast<std::size_t>(actions_each));
  }
  std::printf("[          ] %d reads while %d writers wrote\n", reads, writers);
}

// A timer rarely hits the short moment in which a transaction is being written (most of the time goes
// into PNG encoding, before it). This VFS forwards everything to SQLite's default VFS, but in the
// middle of the n-th write to the database or its WAL it writes half the buffer and SIGKILLs the
// process, so the kill lands inside a transaction or a checkpoint by construction.
namespace kill_vfs {

sqlite3_vfs* real_vfs = nullptr;
sqlite3_vfs shim_vfs;
sqlite3_io_methods shim_methods;
long writes_left = 0;

struct File {
  sqlite3_file base;
  sqlite3_file* real;  // the default VFS's file, allocated right after this struct
  bool counted;        // main database or WAL (not journals, temp files or the shared-memory index)
};

sqlite3_file* real_of(sqlite3_file* file) { return reinterpret_cast<File*>(file)->real; }

int x_write(sqlite3_file* file, const void* data, int bytes, sqlite3_int64 offset) {
  sqlite3_file* real = real_of(file);
  if (reinterpret_cast<File*>(file)->counted && --writes_left == 0) {
    real->pMethods->xWrite(real, data, bytes / 2, offset);
    raise(SIGKILL);
  }
  return real->pMethods->xWrite(real, data, bytes, offset);
}

int x_open(sqlite3_vfs* /*vfs*/, sqlite3_filename name, sqlite3_file* file, int flags, int* out_flags) {
  File* shim = reinterpret_cast<File*>(file);
  shim->real = reinterpret_cast<sqlite3_file*>(shim + 1);
  shim->counted = (flags & (SQLITE_OPEN_MAIN_DB | SQLITE_OPEN_WAL)) != 0;
  const int rc = real_vfs->xOpen(real_vfs, name, shim->real, flags, out_flags);
  // SQLite calls xClose only when pMethods is set, so leave it null when the real open failed.
  shim->base.pMethods = rc == SQLITE_OK && shim->real->pMethods != nullptr ? &shim_methods : nullptr;
  return rc;
}

// The remaining methods forward unchanged.
int x_close(sqlite3_file* f) { return real_of(f)->pMethods->xClose(real_of(f)); }
int x_read(sqlite3_file* f, void* p, int n, sqlite3_int64 o) {
  return real_of(f)->pMethods->xRead(real_of(f), p, n, o);
}
int x_truncate(sqlite3_file* f, sqlite3_int64 s) { return real_of(f)->pMethods->xTruncate(real_of(f), s); }
int x_sync(sqlite3_file* f, int flags) { return real_of(f)->pMethods->xSync(real_of(f), flags); }
int x_file_size(sqlite3_file* f, sqlite3_int64* s) { return real_of(f)->pMethods->xFileSize(real_of(f), s); }
int x_lock(sqlite3_file* f, int l) { return real_of(f)->pMethods->xLock(real_of(f), l); }
int x_unlock(sqlite3_file* f, int l) { return real_of(f)->pMethods->xUnlock(real_of(f), l); }
int x_check_lock(sqlite3_file* f, int* r) { return real_of(f)->pMethods->xCheckReservedLock(real_of(f), r); }
int x_control(sqlite3_file* f, int op, void* a) { return real_of(f)->pMethods->xFileControl(real_of(f), op, a); }
int x_sector_size(sqlite3_file* f) { return real_of(f)->pMethods->xSectorSize(real_of(f)); }
int x_device(sqlite3_file* f) { return real_of(f)->pMethods->xDeviceCharacteristics(real_of(f)); }
int x_shm_map(sqlite3_file* f, int page, int size, int extend, void volatile** p) {
  return real_of(f)->pMethods->xShmMap(real_of(f), page, size, extend, p);
}
int x_shm_lock(sqlite3_file* f, int offset, int n, int flags) {
  return real_of(f)->pMethods->xShmLock(real_of(f), offset, n, flags);
}
void x_shm_barrier(sqlite3_file* f) { real_of(f)->pMethods->xShmBarrier(real_of(f)); }
int x_shm_unmap(sqlite3_file* f, int del) { return real_of(f)->pMethods->xShmUnmap(real_of(f), del); }
int x_fetch(sqlite3_file* f, sqlite3_int64 o, int n, void** p) {
  return real_of(f)->pMethods->xFetch(real_of(f), o, n, p);
}
int x_unfetch(sqlite3_file* f, sqlite3_int64 o, void* p) { return real_of(f)->pMethods->xUnfetch(real_of(f), o, p); }

// Makes the shim the default VFS of this process (the child's), killing at the n-th counted write.
void install(long kill_at_write) {
  writes_left = kill_at_write;
  real_vfs = sqlite3_vfs_find(nullptr);
  shim_vfs = *real_vfs;  // the other VFS methods (delete, access, time, ...) stay the default's
  shim_vfs.zName = "pickahead_kill_vfs";
  shim_vfs.pNext = nullptr;
  shim_vfs.szOsFile = static_cast<int>(sizeof(File)) + real_vfs->szOsFile;
  shim_vfs.xOpen = x_open;
  // The unix VFS's files are version 3 (shared memory and mmap); forwarding all of them keeps WAL working.
  shim_methods = {3,         x_close,      x_read,    x_write,       x_truncate,  x_sync,    x_file_size,
                  x_lock,    x_unlock,     x_check_lock, x_control, x_sector_size, x_device, x_shm_map,
                  x_shm_lock, x_shm_barrier, x_shm_unmap, x_fetch,  x_unfetch};
  sqlite3_vfs_register(&shim_vfs, 1);
}

}  // namespace kill_vfs

TEST_F(CrashConsistency, KillInsideAWriteLeavesAConsistentDataset) {
  const std::string file = path("torn.db");
  { Dataset::open(file, OpenMode::create_or_open); }
  const std::vector<OrthographicImage> images = distinct_images();
  // An action writes some 50 times (its PNG blobs page by page, the row, index pages, the commit);
  // stepping by 7, coprime to that, moves the kill to a different point of the cycle every round.
  int kills = 0;
  for (long kill_at = 1; kill_at <= 220; kill_at += 7, ++kills) {
    SCOPED_TRACE("killed at write " + std::to_string(kill_at));
    const pid_t child = fork();
    ASSERT_GE(child, 0) << "fork failed";
    if (child == 0) {
      kill_vfs::install(kill_at);
      record_until_killed(file, images);
    }
    expect_killed(child);
    check_consistent(file);
  }
  std::printf("[          ] %lld actions survived %d kills inside writes\n",
              static_cast<long long>(Dataset::open(file, OpenMode::read_only).action_count()), kills);
}

}  // namespace
}  // namespace pickahead
