"""Demonstration data (docs/design.md §1.1, §6): `datasets` (collect over the
server's Demonstrate, Minari-layout files), `mixing` (DAgger's mixture with a
client-side pupil) and `features` (named observation features). h5py is
imported only where a dataset file is read or written."""
