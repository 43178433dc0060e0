// hexa.h compiles as C++17 (-Wall -Wextra -Werror) and links: its `extern "C"` block, the
// opaque types and the constants. Run by tests/test_ffi.py.

#include "hexa.h"

#include <array>
#include <cstdio>

int main() {
    HexaMachine *m = nullptr;
    if (hexa_machine_ingersoll("SS", &m) != HEXA_OK) return 1;
    std::array<double, 6> q{}, l{};
    HexaStatus s = hexa_machine_home(m, q.data(), q.size());
    if (s == HEXA_OK) s = hexa_ik(m, q.data(), q.size(), l.data(), l.size());
    // An error through the same header: a wrong length.
    const HexaStatus bad = hexa_ik(m, q.data(), 5, l.data(), l.size());
    hexa_machine_free(m);
    if (s != HEXA_OK || bad != HEXA_ERR_LENGTH || !(l[0] > 2.5 && l[0] < 4.2)) return 1;
    std::puts("hexa.h as C++17: ok");
    return 0;
}
