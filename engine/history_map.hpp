// The contact histories by key across a Verlet build (System::history_by_key and
// set_histories): a flat hash table, open addressing with linear probing into a
// power-of-two table of indices into the entries, kept in insertion order (no node per
// entry and no prime modulus per look-up, as std::unordered_map would have: with those
// the hand-over of a dense frictional layer's histories costs about 3 % of its step).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "engine/records.hpp"

namespace vibroshear {

class HistoryMap {
public:
    using Entry = std::pair<std::uint64_t, Vec4>;
    // Inserts (key, h) unless the key is in already (as std::unordered_map::emplace).
    void emplace(std::uint64_t key, const Vec4& h) {
        if (2 * (entries_.size() + 1) > table_.size()) grow();
        std::size_t s = slot(key);
        for (; table_[s] >= 0; s = (s + 1) & mask_)
            if (entries_[static_cast<std::size_t>(table_[s])].first == key) return;
        table_[s] = static_cast<std::int32_t>(entries_.size());
        entries_.emplace_back(key, h);
    }
    // The history of `key`, or nullptr.
    const Vec4* find(std::uint64_t key) const {
        if (entries_.empty()) return nullptr;
        for (std::size_t s = slot(key); table_[s] >= 0; s = (s + 1) & mask_) {
            const Entry& e = entries_[static_cast<std::size_t>(table_[s])];
            if (e.first == key) return &e.second;
        }
        return nullptr;
    }
    bool empty() const { return entries_.empty(); }
    std::size_t size() const { return entries_.size(); }
    auto begin() const { return entries_.begin(); }
    auto end() const { return entries_.end(); }

private:
    std::size_t slot(std::uint64_t key) const { return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_); }
    void grow() {
        const std::size_t size = table_.empty() ? 1024 : 2 * table_.size();
        table_.assign(size, -1);
        mask_ = size - 1;
        shift_ = 64;
        for (std::size_t s = size; s > 1; s >>= 1) --shift_;
        for (std::size_t k = 0; k < entries_.size(); ++k) {
            std::size_t s = slot(entries_[k].first);
            while (table_[s] >= 0) s = (s + 1) & mask_;
            table_[s] = static_cast<std::int32_t>(k);
        }
    }
    std::vector<Entry> entries_;
    std::vector<std::int32_t> table_;
    std::size_t mask_ = 0;
    int shift_ = 64;
};

}  // namespace vibroshear
