#include "table_lookup.h"

#include <map>
#include <mutex>
#include <utility>

namespace vs {

// The shared set for one Eq1Tables and one key, built by `make` the first
// time (weak pointers: a set lives as long as a leaf uses it; the tables'
// owner is checked too, so a freed Eq1Tables at a reused address is no match).
std::shared_ptr<const TableSet> sharedTableSet(const std::shared_ptr<Eq1Tables>& tables,
                                               const std::string& key,
                                               const std::function<TableSet()>& make) {
  struct Entry {
    std::weak_ptr<Eq1Tables> owner;
    std::weak_ptr<const TableSet> set;
  };
  static std::mutex mutex;
  static std::map<std::pair<const Eq1Tables*, std::string>, Entry> cache;
  const auto k = std::make_pair(tables.get(), key);
  {
    std::lock_guard lock(mutex);
    if (auto it = cache.find(k); it != cache.end()) {
      if (it->second.owner.lock() == tables)
        if (auto set = it->second.set.lock()) return set;
    }
  }
  auto set = std::make_shared<const TableSet>(make());
  std::lock_guard lock(mutex);
  if (cache.size() > 4096)
    std::erase_if(cache, [](const auto& e) { return e.second.set.expired(); });
  cache[k] = Entry{tables, set};
  return set;
}

}  // namespace vs
