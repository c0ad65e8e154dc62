#include "replanbench/sim/data_pool.h"

#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace replanbench::sim {

namespace {

using Sizes = std::vector<int>;

// every size field of mjModel, nq to nbuffer (all int in MuJoCo 2.2.2)
Sizes SizesOf(const mjModel* m) { return Sizes(&m->nq, &m->nbuffer + 1); }

struct Pool {
  std::mutex mutex;
  std::vector<std::pair<Sizes, mjData*>> kept;
  std::unordered_map<const mjData*, Sizes> out;  // handed out, by data
};

Pool& ThePool() {
  static Pool* pool = new Pool();  // never destroyed: a Sim may outlive static destructors
  return *pool;
}

}  // namespace

mjData* MakeData(const mjModel* m) {
  Pool& pool = ThePool();
  Sizes sizes = SizesOf(m);
  mjData* d = nullptr;
  {
    std::lock_guard<std::mutex> lock(pool.mutex);
    for (auto it = pool.kept.begin(); it != pool.kept.end(); ++it) {
      if (it->first == sizes) {
        d = it->second;
        pool.kept.erase(it);
        break;
      }
    }
  }
  if (d) {
    mj_resetData(m, d);
  } else {
    d = mj_makeData(m);
    if (!d) return nullptr;
  }
  std::lock_guard<std::mutex> lock(pool.mutex);
  pool.out[d] = std::move(sizes);
  return d;
}

void ReleaseData(mjData* d) {
  if (!d) return;
  Pool& pool = ThePool();
  {
    std::lock_guard<std::mutex> lock(pool.mutex);
    auto it = pool.out.find(d);
    if (it != pool.out.end()) {
      Sizes sizes = std::move(it->second);
      pool.out.erase(it);
      if (pool.kept.size() < kKeptData) {
        pool.kept.emplace_back(std::move(sizes), d);
        return;
      }
    }
  }
  mj_deleteData(d);
}

void DiscardData(mjData* d) {
  if (!d) return;
  Pool& pool = ThePool();
  {
    std::lock_guard<std::mutex> lock(pool.mutex);
    pool.out.erase(d);
  }
  mj_deleteData(d);
}

}  // namespace replanbench::sim
