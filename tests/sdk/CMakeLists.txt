# The installed SDK's bearnav aligns with its default config, so the shipped orb and histogram
# must be there.
bearnav_add_script_test(NAME sdk.out_of_tree_plugin SCRIPT sdk_test.sh PLUGINS orb histogram)
