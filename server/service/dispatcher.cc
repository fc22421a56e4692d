#include "server/service/dispatcher.h"

#include <pthread.h>

#include <algorithm>
#include <string>
#include <utility>

namespace eddy::service {

Dispatcher& Dispatcher::Default() {
  // Never destroyed: hubs post until the last session is gone, which may
  // be after main returns.
  static Dispatcher* const dispatcher =
      new Dispatcher(std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / 4));
  return *dispatcher;
}

Dispatcher::Dispatcher(int threads) {
  for (int i = 0; i < std::max(1, threads); ++i) {
    threads_.emplace_back([this, i] {
      // Named like the simulation's threads (scheduler.cc), so eddy_load
      // and top -H tell the streams' CPU apart.
      const std::string name = "eddy-stream-" + std::to_string(i);
      pthread_setname_np(pthread_self(), name.c_str());
      Loop();
    });
  }
}

Dispatcher::~Dispatcher() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  for (std::thread& t : threads_) t.join();
}

void Dispatcher::Post(std::function<void()> task) {
  absl::MutexLock lock(&mu_);
  tasks_.push_back(std::move(task));
}

void Dispatcher::Loop() {
  for (;;) {
    std::function<void()> task;
    {
      absl::MutexLock lock(&mu_);
      auto ready = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
        return stopping_ || !tasks_.empty();
      };
      mu_.Await(absl::Condition(&ready));
      if (tasks_.empty()) return;  // stopping, and every task has run
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    task();
  }
}

}  // namespace eddy::service
