"""Files the package writes: outputs that never destroy a user's file (checks, atomic
writes, locks, ownership marks), NetCDF with its CF-1.10 metadata, provenance."""
