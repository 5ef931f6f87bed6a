// A map that remembers which entries were used last, each entry with a cost its owner states
// (bytes, usually), so that the owner can drop the least recently used ones until the total fits
// its budget. Not thread-safe: the owner locks. The planner's value functions and the service's
// frames and live predictors are cached in one.
#pragma once

#include <cstddef>
#include <functional>
#include <list>
#include <optional>
#include <unordered_map>
#include <utility>

namespace pss {

template <typename Key, typename Value, typename Hash = std::hash<Key>>
class LruCache {
 public:
  struct Entry {
    Key key;
    Value value;
    std::size_t cost = 0;
  };

  // the value of `key`, now the most recently used; nullptr when absent
  Value* get(const Key& key) {
    const auto it = index_.find(key);
    if (it == index_.end()) return nullptr;
    entries_.splice(entries_.begin(), entries_, it->second);
    return &it->second->value;
  }

  // inserts or replaces `key` as the most recently used entry
  void put(const Key& key, Value value, std::size_t cost) {
    erase(key);
    entries_.push_front({key, std::move(value), cost});
    index_.emplace(key, entries_.begin());
    cost_ += cost;
  }

  // removes `key`; false when it was not there
  bool erase(const Key& key) {
    const auto it = index_.find(key);
    if (it == index_.end()) return false;
    cost_ -= it->second->cost;
    entries_.erase(it->second);
    index_.erase(it);
    return true;
  }

  // removes and returns the least recently used entry; nothing when empty
  std::optional<Entry> pop_oldest() {
    if (entries_.empty()) return std::nullopt;
    Entry e = std::move(entries_.back());
    index_.erase(e.key);
    entries_.pop_back();
    cost_ -= e.cost;
    return e;
  }

  // drops the least recently used entries while the total cost exceeds `budget`
  void shrink_to(std::size_t budget) {
    while (cost_ > budget && !entries_.empty()) pop_oldest();
  }

  std::size_t cost() const { return cost_; }
  std::size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }

 private:
  std::list<Entry> entries_;  // most recently used first
  std::unordered_map<Key, typename std::list<Entry>::iterator, Hash> index_;
  std::size_t cost_ = 0;
};

}  // namespace pss
