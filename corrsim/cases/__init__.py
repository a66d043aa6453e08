"""Single contact cases of the command line (``corrsim contact solve``, ``contact geometry``): a case file read,
checked and solved by the contact kernels.

Imports ``corrsim.study`` and the foundations."""
