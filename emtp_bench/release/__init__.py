"""Releases: a public copy of a build with its evaluation answers withheld, the private
answer key, and the dataset card written into builds and releases (docs/release.md)."""
