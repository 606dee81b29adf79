// Consumer check (C++): the installed wrapper header.
#include <digilap.hpp>
#include <cstdio>

int main() try {
    digilap::Shape sphere("sphere");
    digilap::Surface surface(digilap::Volume::from_shape(sphere, 0.2));
    digilap::Operator combi(surface, digilap::OperatorParams(DIGILAP_OP_COMBI));
    auto lu = combi.apply(std::vector<double>(surface.size(), 1.0));
    for (double v : lu) {
        if (v != 0.0) return 1;  // L·1 = 0
    }
    try {
        digilap::Shape bad("no-such-shape");
        return 1;
    } catch (const digilap::Error &e) {
        if (e.status() != DIGILAP_PARSE_ERROR) return 1;
    }
    std::printf("consumer (C++): digilap %s, %zu surfels\n", digilap::version().c_str(),
                surface.size());
    return surface.size() == 438 ? 0 : 1;
} catch (const digilap::Error &e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
}
