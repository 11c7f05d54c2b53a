// kernels: see kernels.h
