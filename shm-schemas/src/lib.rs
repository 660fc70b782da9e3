//! shm-schemas
