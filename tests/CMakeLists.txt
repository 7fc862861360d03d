# placeholder; the test suite is being written
