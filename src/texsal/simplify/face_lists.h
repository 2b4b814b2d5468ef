// Internal to the simplify module: the per-vertex face lists of the Simplifier (simplifier.h).
#pragma once

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <vector>

namespace texsal {
namespace simplify_internal {

/// The faces of each vertex, every list in one pool (no allocation per vertex): list v is
/// pool_[begin_[v], begin_[v] + size_[v]) with room for cap_[v]. A list that outgrows its room
/// moves to the pool's end with twice the room (amortised O(1) a face), or, if the append names
/// an arena, to the arena's next free room: threads that append to lists of their own vertices,
/// each with its own arena, never reallocate the pool. A list read through operator[] stays
/// valid until the next push_back() or append().
class FaceLists {
 public:
  /// A range of the pool reserved for one thread's moved lists: [next, end) is free.
  struct Arena {
    uint32_t next = 0, end = 0;
  };
  struct List {
    const int32_t *b, *e;
    const int32_t* begin() const { return b; }
    const int32_t* end() const { return e; }
    size_t size() const { return static_cast<size_t>(e - b); }
    bool empty() const { return b == e; }
    int32_t operator[](size_t i) const { return b[i]; }
  };
  /// n empty lists with room for room[v] faces each.
  void init(const std::vector<int32_t>& room) {
    const size_t n = room.size();
    begin_.resize(n);
    size_.assign(n, 0);
    cap_.assign(room.begin(), room.end());
    uint32_t at = 0;
    for (size_t v = 0; v < n; ++v) {
      begin_[v] = at;
      at += static_cast<uint32_t>(room[v]);
    }
    pool_.assign(at, 0);
  }
  int32_t num_lists() const { return static_cast<int32_t>(begin_.size()); }
  /// A new empty list (no room yet); returns its index.
  int32_t add_list() {
    begin_.push_back(static_cast<uint32_t>(pool_.size()));
    size_.push_back(0);
    cap_.push_back(0);
    return num_lists() - 1;
  }
  List operator[](int32_t v) const {
    const int32_t* b = pool_.data() + begin_[v];
    return {b, b + size_[v]};
  }
  void push_back(int32_t v, int32_t f) {
    reserve(v, size_[v] + 1);
    pool_[begin_[v] + size_[v]++] = f;
  }
  /// Removes the first f of list v (which holds it), keeping the order of the rest.
  void erase_first(int32_t v, int32_t f) {
    int32_t* b = data(v);
    int32_t* e = b + size_[v];
    int32_t* at = std::find(b, e, f);
    std::copy(at + 1, e, at);
    --size_[v];
  }
  /// Removes the faces of list v for which pred(f) holds, keeping the order of the rest.
  template <typename Pred>
  void remove_if(int32_t v, Pred pred) {
    int32_t* b = data(v);
    size_[v] = static_cast<uint32_t>(std::remove_if(b, b + size_[v], pred) - b);
  }
  /// Appends list r to list s (keeping both orders) and empties r. If s has no room but r has,
  /// the two swap their room. With an arena, the room comes from it (fits() must hold).
  void append(int32_t s, int32_t r, Arena* arena = nullptr) {
    const uint32_t total = size_[s] + size_[r];
    if (cap_[s] < total && cap_[r] >= total) {
      int32_t* rb = data(r);
      std::copy_backward(rb, rb + size_[r], rb + total);
      std::copy(data(s), data(s) + size_[s], rb);
      std::swap(begin_[s], begin_[r]);
      std::swap(cap_[s], cap_[r]);
    } else {
      reserve(s, total, arena);
      std::copy(data(r), data(r) + size_[r], data(s) + size_[s]);
    }
    size_[s] = total;
    size_[r] = 0;
  }
  /// A new arena of n free entries at the pool's end.
  Arena add_arena(uint32_t n) {
    const uint32_t at = static_cast<uint32_t>(pool_.size());
    pool_.resize(pool_.size() + n);
    return {at, at + n};
  }
  /// Whether append(s, r, &arena) finds the room it needs.
  bool fits(int32_t s, int32_t r, const Arena& arena) const {
    const uint32_t total = size_[s] + size_[r];
    return total <= cap_[s] || total <= cap_[r] || room_for(total) <= arena.end - arena.next;
  }

 private:
  static uint32_t room_for(uint32_t n) { return std::max<uint32_t>(4, 2 * n); }
  int32_t* data(int32_t v) { return pool_.data() + begin_[v]; }
  void reserve(int32_t v, uint32_t n, Arena* arena = nullptr) {
    if (n <= cap_[v]) return;
    const uint32_t cap = room_for(n);
    uint32_t at;
    if (arena) {
      assert(cap <= arena->end - arena->next);
      at = arena->next;
      arena->next += cap;
    } else {
      at = static_cast<uint32_t>(pool_.size());
      pool_.resize(pool_.size() + cap);
    }
    std::copy(pool_.begin() + begin_[v], pool_.begin() + begin_[v] + size_[v], pool_.begin() + at);
    begin_[v] = at;
    cap_[v] = cap;
  }
  std::vector<int32_t> pool_;
  std::vector<uint32_t> begin_, size_, cap_;
};

}  // namespace simplify_internal
}  // namespace texsal
