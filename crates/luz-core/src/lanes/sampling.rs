//! STUB (lead's scratch branch).
