"""First-party rwsdk readers (each module one dataset format)."""
