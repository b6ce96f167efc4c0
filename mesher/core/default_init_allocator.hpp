#pragma once
// An allocator whose value-less construct default-initialises: a std::vector<int> with it grows
// by resize() without writing zeros. For large arrays that are filled right after (the vertices'
// stars, 85 MB at 5.35M tetrahedra), the zeroing would be a whole extra pass over fresh pages.

#include <memory>
#include <new>
#include <type_traits>
#include <utility>

namespace molmesh {

template <class T, class Base = std::allocator<T>>
class DefaultInitAllocator : public Base {
  using Traits = std::allocator_traits<Base>;

 public:
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U, typename Traits::template rebind_alloc<U>>;
  };
  using Base::Base;

  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    Traits::construct(static_cast<Base&>(*this), p, std::forward<Args>(args)...);
  }
};

}  // namespace molmesh
