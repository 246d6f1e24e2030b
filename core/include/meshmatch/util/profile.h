// meshmatch — named wall-clock seconds of a computation's sub-steps (the matcher's profile:
// MatchResult::profile, bench/README "Speed").
#pragma once

#include <chrono>
#include <mutex>
#include <string>
#include <vector>

namespace meshmatch {

struct ProfileEntry {
  std::string name;  // "stage.sub_step" (e.g. "prepare.source.landmark_fields", "run2.finalists.align")
  double seconds = 0;  // wall-clock, summed over the `count` times it ran
  int count = 0;
};

// Entries in order of first appearance; add() is thread-safe (sub-steps that run concurrently
// each add their own wall time, so entries of concurrent steps may sum to more than the stage).
class Profile {
 public:
  void add(const std::string& name, double seconds);
  void clear();
  std::vector<ProfileEntry> entries() const;

 private:
  mutable std::mutex mutex_;
  std::vector<ProfileEntry> entries_;
};

// Adds the seconds from its construction to stop() (or its destruction, if not stopped) to
// `profile` under `name`; a null profile records nothing.
class ProfileTimer {
 public:
  ProfileTimer(Profile* profile, std::string name)
      : profile_(profile), name_(std::move(name)), t0_(std::chrono::steady_clock::now()) {}
  ~ProfileTimer() { stop(); }
  ProfileTimer(const ProfileTimer&) = delete;
  ProfileTimer& operator=(const ProfileTimer&) = delete;
  void stop() {
    if (!profile_) return;
    profile_->add(name_, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
    profile_ = nullptr;
  }

 private:
  Profile* profile_;
  std::string name_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace meshmatch
