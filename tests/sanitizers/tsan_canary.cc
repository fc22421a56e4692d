// Two data races in eddy's namespace, for scripts/test-tsan.sh to find:
// ThreadSanitizer must report both, and the script's classification must
// count both as eddy's (one on a plain int written by eddy's code, one on a
// std::vector whose accesses are inlined library code called by eddy's).
// If it does not, the TSan gate is blind and the script fails. Built only
// with EDDY_SANITIZE=thread; never run as a test of its own.

#include <thread>
#include <vector>

namespace eddy {
namespace {

int counter = 0;
std::vector<int> values;

// noinline: each racing access has an eddy:: frame of its own.
[[gnu::noinline]] void Bump() { ++counter; }
[[gnu::noinline]] void Append(int value) { values.push_back(value); }

}  // namespace
}  // namespace eddy

int main() {
  std::thread a([] {
    eddy::Bump();
    eddy::Append(1);
  });
  std::thread b([] {
    eddy::Bump();
    eddy::Append(2);
  });
  a.join();
  b.join();
  return eddy::counter == 2 ? 0 : 1;
}
