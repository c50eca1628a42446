#pragma once
// Plugins are built with hidden visibility; everything they share with the host (interfaces,
// their type_info, exceptions) must stay visible so dynamic_cast and catch work across objects.
#define BEARNAV_API __attribute__((visibility("default")))
