#include <meshmatch/util/profile.h>

namespace meshmatch {

void Profile::add(const std::string& name, double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (ProfileEntry& e : entries_)
    if (e.name == name) {
      e.seconds += seconds;
      ++e.count;
      return;
    }
  entries_.push_back({name, seconds, 1});
}

void Profile::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.clear();
}

std::vector<ProfileEntry> Profile::entries() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_;
}

}  // namespace meshmatch
