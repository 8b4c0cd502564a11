// The writer process of the crash test (library_crash_test.cpp): opens the library
// and mutates it forever, until the test kills it with SIGKILL.
//
// Usage: pbd_library_writer LIBRARY SEED
//
// Protocol on stdout, one line per event, flushed at once:
//   BEGIN <op> <id> <document>   before a call: the action as it will be if the call
//                                commits (<document> is one-line exchange JSON; "-"
//                                for remove); <id> is the action operated on (0 for insert)
//   DONE <op> <id>               after the call returned (committed); for insert and
//                                duplicate <id> is the new action's id
// A line is written only after the previous call returned, so every DONE is a commit
// the library promised to keep.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <string>

#include "core/library_test_support.h"
#include "pbd/core/action_library.h"
#include "pbd/core/json_exchange.h"

namespace {

void emit(std::string line) {
  while (!line.empty() && line.back() == '\n') line.pop_back();  // the JSON ends with one
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s LIBRARY SEED\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  const std::string seed_text = argv[2];
  std::mt19937 rng(static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10)));
  try {
    pbd::ActionLibrary lib = pbd::ActionLibrary::open(path);
    emit("OPENED");
    int counter = 0;
    auto freshName = [&] { return "w" + seed_text + "-" + std::to_string(++counter); };
    for (;;) {
      const auto entries = lib.list();
      int op = std::uniform_int_distribution<int>(0, 4)(rng);
      if (entries.size() < 3) op = 0;
      if (entries.size() > 12) op = 4;
      const std::int64_t target =
          entries.empty() ? 0
                          : entries[std::uniform_int_distribution<std::size_t>(0, entries.size() - 1)(rng)].id;
      switch (op) {
        case 0: {
          const pbd::Action a = pbd::test::randomAction(rng, freshName(), 300);
          emit("BEGIN insert 0 " + pbd::exportActionsJson({a}, -1));
          const std::int64_t id = lib.insert(a);
          emit("DONE insert " + std::to_string(id));
          break;
        }
        case 1: {
          pbd::Action a = pbd::test::randomlyEdited(*lib.load(target), rng);
          emit("BEGIN save " + std::to_string(target) + " " + pbd::exportActionsJson({a}, -1));
          lib.save(a);
          emit("DONE save " + std::to_string(target));
          break;
        }
        case 2: {
          pbd::Action a = *lib.load(target);
          a.name = freshName();
          emit("BEGIN rename " + std::to_string(target) + " " + pbd::exportActionsJson({a}, -1));
          lib.rename(target, a.name);
          emit("DONE rename " + std::to_string(target));
          break;
        }
        case 3: {
          pbd::Action a = *lib.load(target);
          a.name = freshName();
          emit("BEGIN duplicate " + std::to_string(target) + " " + pbd::exportActionsJson({a}, -1));
          const std::int64_t id = lib.duplicate(target, a.name);
          emit("DONE duplicate " + std::to_string(id));
          break;
        }
        default: {
          emit("BEGIN remove " + std::to_string(target) + " -");
          lib.remove(target);
          emit("DONE remove " + std::to_string(target));
          break;
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pbd_library_writer: %s\n", e.what());
    return 1;
  }
}
