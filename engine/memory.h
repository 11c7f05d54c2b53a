// The machine's memory, for budgets that refuse work which cannot fit before it is attempted.
#pragma once

#include <cstdint>
#include <string>

namespace eddy {

// Physical memory in bytes (sysconf); 0 when unknown.
std::uint64_t physicalMemoryBytes();
// The most one input may ask Eddy to allocate: half the physical memory (16 GiB when it is unknown).
std::uint64_t memoryBudgetBytes();
// "1.5 GiB", "320 MiB", "12 KiB", "100 bytes".
std::string formatBytes(double bytes);

}  // namespace eddy
