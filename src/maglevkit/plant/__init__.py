"""The rig model: parameters, force laws, instruments and the compiled plant kernels."""
